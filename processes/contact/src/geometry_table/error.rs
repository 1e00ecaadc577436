//! Errors of the contact geometry tables.

/// Errors of building, reading or writing a geometry table.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    #[error("geometry table cache {path}: {source}")]
    CacheIo {
        path: String,
        #[source]
        source: std::io::Error,
    },
    #[error("geometry table cache {path}: encoding failed: {why}")]
    Encode { path: String, why: String },
}
