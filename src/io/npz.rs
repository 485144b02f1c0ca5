//! Arrays of `.npz` archives as numpy writes them (`savez`, `savez_compressed`), read as
//! f64 whatever their numeric dtype, with their shape.

use std::path::Path;

use crate::{Error, Result};

type Archive = npyz::npz::NpzArchive<std::io::BufReader<std::fs::File>>;

fn open(path: &Path) -> Result<Archive> {
    npyz::npz::NpzArchive::open(path)
        .map_err(|e| Error::format(path, format!("not a readable .npz archive: {e}")))
}

/// Reads array `name` of the archive at `path` as f64 whatever its numeric dtype; `None` when absent.
pub(crate) fn read_array(path: &Path, name: &str) -> Result<Option<(Vec<u64>, Vec<f64>)>> {
    let mut archive = open(path)?;
    let Some(array) = archive
        .by_name(name)
        .map_err(|e| Error::format(path, format!("array `{name}`: {e}")))?
    else {
        return Ok(None);
    };
    let shape = array.shape().to_vec();
    if array.order() != npyz::Order::C {
        return Err(Error::format(
            path,
            format!("array `{name}` is in Fortran order; expected C order"),
        ));
    }
    let dtype = array.dtype().descr();
    let bad = |e: std::io::Error| Error::format(path, format!("array `{name}` ({dtype}): {e}"));
    let values: Vec<f64> = match dtype.trim_matches('\'').trim_start_matches(['<', '|', '=']) {
        "f4" => array
            .into_vec::<f32>()
            .map_err(bad)?
            .into_iter()
            .map(f64::from)
            .collect(),
        "f8" => array.into_vec::<f64>().map_err(bad)?,
        "i8" => array
            .into_vec::<i64>()
            .map_err(bad)?
            .into_iter()
            .map(|v| v as f64)
            .collect(),
        "i4" => array
            .into_vec::<i32>()
            .map_err(bad)?
            .into_iter()
            .map(f64::from)
            .collect(),
        "u8" => array
            .into_vec::<u64>()
            .map_err(bad)?
            .into_iter()
            .map(|v| v as f64)
            .collect(),
        "b1" => array
            .into_vec::<bool>()
            .map_err(bad)?
            .into_iter()
            .map(|v| if v { 1.0 } else { 0.0 })
            .collect(),
        "u4" => array
            .into_vec::<u32>()
            .map_err(bad)?
            .into_iter()
            .map(f64::from)
            .collect(),
        other => {
            return Err(Error::format(
                path,
                format!(
                    "array `{name}` has dtype {other}; expected little-endian float32/64, int32/64, uint32/64 or bool"
                ),
            ));
        }
    };
    Ok(Some((shape, values)))
}

pub(crate) fn required(path: &Path, name: &str) -> Result<(Vec<u64>, Vec<f64>)> {
    read_array(path, name)?.ok_or_else(|| Error::format(path, format!("missing array `{name}`")))
}
