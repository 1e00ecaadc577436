//! Where computed modes are cached by every process that computes them (the flexible wheelset's and the flexible track's, bincode
//! files keyed by a hash of their inputs): `$RAILCOSIM_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/railcosim`, else `~/.cache/railcosim`, else a folder in the temp directory.

use std::path::PathBuf;

/// The environment variable that moves the cache.
pub const CACHE_ENV: &str = "RAILCOSIM_CACHE_DIR";

/// The cache directory for computed modes.
pub fn cache_dir() -> PathBuf {
    let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    env(CACHE_ENV)
        .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("railcosim")))
        .or_else(|| env("HOME").map(|d| d.join(".cache").join("railcosim")))
        .unwrap_or_else(|| std::env::temp_dir().join("railcosim-cache"))
}
