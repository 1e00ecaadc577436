//! Where computed modes are cached: `railcosim_shared::cache` (`$RAILCOSIM_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/railcosim`, else `~/.cache/railcosim`, else a folder in the temp
//! directory; the variable: `railcosim_shared::cache::CACHE_ENV`), shared with the model
//! processes that load the modes at start.

pub use railcosim_shared::cache::cache_dir;
