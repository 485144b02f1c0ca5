//! Readers and writers of the file formats (docs/formats.md).

pub mod colmap;
pub mod exif;
pub mod export;
pub mod floorplan;
pub mod gltf;
pub mod heic;
pub mod input;
#[cfg(feature = "heic")]
mod libheif;
pub mod limits;
pub mod nerfstudio;
pub mod npz;
pub mod pairs_npz;
pub mod photo;
pub mod realestate10k;
pub mod reference_cache;
pub mod session;
pub mod structured3d;
#[cfg(test)]
mod tests;
mod writes;

pub use photo::{decode_image, decode_photo, read_image, read_photo};
pub(crate) use writes::write_atomic_with;
pub use writes::{write_atomic, write_atomic_all};

use std::path::Path;

use crate::{Error, Result};

/// Reads a whole file of at most `max_bytes` (its length is checked before reading),
/// naming it in the error.
pub fn read_file_at_most(path: &Path, max_bytes: u64) -> Result<Vec<u8>> {
    let length = std::fs::metadata(path)
        .map_err(|e| Error::io(path, e))?
        .len();
    if length > max_bytes {
        return Err(Error::format(
            path,
            format!(
                "{length} bytes: larger than the {max_bytes} this program reads for such a file (roomlayout::io::limits)"
            ),
        ));
    }
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// Reads a whole text or JSON file (at most [`limits::MAX_TEXT_FILE_BYTES`]), naming it in
/// the error.
pub fn read_file(path: &Path) -> Result<Vec<u8>> {
    read_file_at_most(path, limits::MAX_TEXT_FILE_BYTES)
}

/// Reads and parses a JSON file (at most [`limits::MAX_TEXT_FILE_BYTES`]), naming it in
/// the error.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    parse_json(path, &read_file(path)?)
}

/// Parses the JSON `bytes` of the file at `path` (named in errors).
pub fn parse_json<T: serde::de::DeserializeOwned>(path: &Path, bytes: &[u8]) -> Result<T> {
    serde_json::from_slice(bytes).map_err(|cause| Error::Json {
        path: path.to_path_buf(),
        cause,
    })
}

/// Parses the bytes of a `models.json` (the content of the file at `path`, which names it
/// in errors): unknown keys and a batch of 0 are refused.
pub fn parse_model_config(path: &Path, bytes: &[u8]) -> Result<crate::model::ModelConfig> {
    let config: crate::model::ModelConfig = parse_json(path, bytes)?;
    if config.batch == Some(0) {
        return Err(Error::format(
            path,
            "\"batch\": 0; expected at least 1 pair per run",
        ));
    }
    Ok(config)
}

/// Reads `models.json` (see [`parse_model_config`]).
pub fn read_model_config(path: &Path) -> Result<crate::model::ModelConfig> {
    parse_model_config(path, &read_file(path)?)
}
