//! Where computed modes are cached (the flexible wheelset's and the flexible track's, bincode
//! files keyed by a hash of their inputs): `$RAILCOSIM_CACHE_DIR`, else
//! `$XDG_CACHE_HOME/railcosim`, else `~/.cache/railcosim`, else a folder in the temp directory.
//! One convention for the launcher and the processes (the contact's geometry tables):
//! [`railcosim_shared::cache`].

pub use railcosim_shared::cache::cache_dir;
