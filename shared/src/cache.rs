//! Where computed data is cached (the flexible wheelset's and the flexible track's modes, the
//! contact geometry tables; bincode files keyed by a hash of their inputs), the same directory
//! for the launcher (CLI commands, the run's warm-up of the cache) and every process that loads
//! them at start: `$RAILCOSIM_CACHE_DIR`, else `$XDG_CACHE_HOME/railcosim`, else
//! `~/.cache/railcosim`, else a folder in the temp directory.

use std::path::PathBuf;

/// The environment variable that moves the cache.
pub const CACHE_ENV: &str = "RAILCOSIM_CACHE_DIR";

/// The cache directory for computed data.
pub fn cache_dir() -> PathBuf {
    let env = |k: &str| std::env::var_os(k).filter(|v| !v.is_empty()).map(PathBuf::from);
    env(CACHE_ENV)
        .or_else(|| env("XDG_CACHE_HOME").map(|d| d.join("railcosim")))
        .or_else(|| env("HOME").map(|d| d.join(".cache").join("railcosim")))
        .unwrap_or_else(|| std::env::temp_dir().join("railcosim-cache"))
}
