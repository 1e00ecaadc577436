//! Where computed modes are cached: the one rule of the shared crate
//! ([`railcosim_shared::cache`]), so that the launcher's commands and the processes of a run
//! (the track process computing the flexible track's rail modes) share one cache.

pub use railcosim_shared::cache::cache_dir;
