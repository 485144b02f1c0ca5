//! Arrays of `.npz` archives as numpy writes them (`savez`, `savez_compressed`), read as
//! f64 whatever their numeric dtype, with their shape. Each array's header is checked
//! before any element is read: its shape against [`MAX_NPZ_ARRAY_ELEMENTS`] and against the
//! bytes its zip entry holds, so a header claiming 10¹² elements is refused, not allocated.

use std::io::{Read, Seek};
use std::path::{Path, PathBuf};

use super::limits::MAX_NPZ_ARRAY_ELEMENTS;
use crate::{Error, Result};

/// An open `.npz` archive, from a file or from bytes; `path` names it in errors.
pub(crate) struct Npz<R: Read + Seek> {
    path: PathBuf,
    archive: npyz::npz::NpzArchive<R>,
}

impl Npz<std::io::BufReader<std::fs::File>> {
    /// Opens the archive at `path`.
    pub(crate) fn open(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
        Self::new(path, std::io::BufReader::new(file))
    }
}

impl<'a> Npz<std::io::Cursor<&'a [u8]>> {
    /// The archive held in `bytes` (the content of the file at `path`).
    pub(crate) fn from_bytes(path: &Path, bytes: &'a [u8]) -> Result<Self> {
        Self::new(path, std::io::Cursor::new(bytes))
    }
}

/// The longest `.npy` header text read (numpy's version 1 limit; it writes far less).
const MAX_HEADER_BYTES: usize = 65_535;

/// The shape and element size an `.npy` header declares, parsed without allocating from
/// it. `None` for the parts npyz reports itself (bad magic, unknown version).
fn declared_shape(header: &[u8]) -> std::result::Result<Option<(Vec<u64>, u64)>, String> {
    if header.len() < 10 || &header[..6] != b"\x93NUMPY" {
        return Ok(None);
    }
    let (length, start) = match header[6] {
        1 => (u16::from_le_bytes([header[8], header[9]]) as usize, 10usize),
        2 | 3 if header.len() >= 12 => (
            u32::from_le_bytes([header[8], header[9], header[10], header[11]]) as usize,
            12,
        ),
        _ => return Ok(None),
    };
    if length > MAX_HEADER_BYTES {
        return Err(format!(
            "its header claims {length} bytes; numpy writes at most {MAX_HEADER_BYTES}"
        ));
    }
    let end = start.saturating_add(length).min(header.len());
    let text = String::from_utf8_lossy(&header[start..end]);
    // numpy writes one flat dict with one tuple (the shape). npyz's Python-literal parser
    // backtracks exponentially on nested literals (found by fuzzing: a 22 kB header took
    // minutes), so nothing else reaches it.
    let count = |c: char| text.chars().filter(|&x| x == c).count();
    if count('{') > 1 || count('(') > 1 || count('[') > 0 {
        return Err(
            "its header is not numpy's flat dict of descr, fortran_order and shape (nested or structured literals are not read)"
                .into(),
        );
    }
    // The dict's keys in either quote style (numpy writes single quotes; a Python
    // literal may have double ones): where the text after `key` starts.
    let after_key = |key: &str| {
        [format!("'{key}'"), format!("\"{key}\"")]
            .iter()
            .find_map(|quoted| text.find(quoted.as_str()).map(|at| at + quoted.len()))
    };
    let Some(at) = after_key("shape") else {
        return Ok(None);
    };
    let after = &text[at..];
    let (Some(open), Some(close)) = (after.find('('), after.find(')')) else {
        return Ok(None);
    };
    if close < open {
        return Ok(None);
    }
    let mut shape = Vec::new();
    for part in after[open + 1..close].split(',') {
        let part = part.trim().trim_end_matches('L');
        if part.is_empty() {
            continue;
        }
        let value: u64 = part
            .parse()
            .map_err(|_| format!("the header's shape has {part:?}, not a length"))?;
        shape.push(value);
    }
    let item_bytes = after_key("descr")
        .and_then(|at| {
            let digits: String = text[at..]
                .split(['\'', '"'])
                .nth(1)?
                .chars()
                .filter(char::is_ascii_digit)
                .collect();
            digits.parse::<u64>().ok()
        })
        .unwrap_or(1)
        .max(1);
    Ok(Some((shape, item_bytes)))
}

impl<R: Read + Seek> Npz<R> {
    fn new(path: &Path, reader: R) -> Result<Self> {
        let archive = npyz::npz::NpzArchive::new(reader)
            .map_err(|e| Error::format(path, format!("not a readable .npz archive: {e}")))?;
        Ok(Npz {
            path: path.to_path_buf(),
            archive,
        })
    }

    /// The file the archive came from.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }

    /// Checks the header of array `name` (stored as `name.npy`) before anything is read
    /// from it: its shape's element count within the limit and within its zip entry.
    fn check_header(&mut self, name: &str) -> Result<()> {
        let path = self.path.clone();
        let entry_name = format!("{name}.npy");
        let zip = self.archive.zip_archive();
        let mut entry = match zip.by_name(&entry_name) {
            Ok(entry) => entry,
            // Absent or unreadable: `by_name` of npyz reports it.
            Err(_) => return Ok(()),
        };
        let entry_bytes = entry.size();
        let mut header = Vec::new();
        (&mut entry)
            .take(MAX_HEADER_BYTES as u64 + 12)
            .read_to_end(&mut header)
            .map_err(|e| Error::format(&path, format!("array `{name}`: {e}")))?;
        let Some((shape, item_bytes)) = declared_shape(&header)
            .map_err(|e| Error::format(&path, format!("array `{name}`: {e}")))?
        else {
            return Ok(());
        };
        let elements = shape
            .iter()
            .try_fold(1u64, |n, &d| n.checked_mul(d))
            .filter(|&n| n <= MAX_NPZ_ARRAY_ELEMENTS)
            .ok_or_else(|| {
                Error::format(
                    &path,
                    format!(
                        "array `{name}` claims shape {shape:?}: more than the {MAX_NPZ_ARRAY_ELEMENTS} elements this program reads (roomlayout::io::limits)"
                    ),
                )
            })?;
        let data_bytes = elements.saturating_mul(item_bytes);
        if data_bytes > entry_bytes {
            return Err(Error::format(
                &path,
                format!(
                    "array `{name}` claims shape {shape:?} ({data_bytes} bytes) but its entry holds {entry_bytes} bytes: the file is truncated or damaged"
                ),
            ));
        }
        Ok(())
    }

    /// Array `name` as f64 whatever its numeric dtype, with its shape; `None` when absent.
    pub(crate) fn read_array(&mut self, name: &str) -> Result<Option<(Vec<u64>, Vec<f64>)>> {
        self.check_header(name)?;
        let path = self.path.clone();
        let Some(array) = self
            .archive
            .by_name(name)
            .map_err(|e| Error::format(&path, format!("array `{name}`: {e}")))?
        else {
            return Ok(None);
        };
        let shape = array.shape().to_vec();
        if array.order() != npyz::Order::C {
            return Err(Error::format(
                &path,
                format!("array `{name}` is in Fortran order; expected C order"),
            ));
        }
        let dtype = array.dtype().descr();
        let bad =
            |e: std::io::Error| Error::format(&path, format!("array `{name}` ({dtype}): {e}"));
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
                    &path,
                    format!(
                        "array `{name}` has dtype {other}; expected little-endian float32/64, int32/64, uint32/64 or bool"
                    ),
                ));
            }
        };
        Ok(Some((shape, values)))
    }

    /// Array `name`, an error naming it when absent.
    pub(crate) fn required(&mut self, name: &str) -> Result<(Vec<u64>, Vec<f64>)> {
        self.read_array(name)?
            .ok_or_else(|| Error::format(&self.path, format!("missing array `{name}`")))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy_header(shape: &str) -> Vec<u8> {
        let dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
        let mut bytes = b"\x93NUMPY\x01\x00".to_vec();
        bytes.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        bytes.extend_from_slice(dict.as_bytes());
        bytes
    }

    #[test]
    fn declared_shapes_are_read_from_the_header_text() {
        assert_eq!(
            declared_shape(&npy_header("(3, 4, 5)")),
            Ok(Some((vec![3, 4, 5], 4)))
        );
        assert_eq!(declared_shape(&npy_header("()")), Ok(Some((vec![], 4))));
        assert_eq!(declared_shape(&npy_header("(7,)")), Ok(Some((vec![7], 4))));
        assert!(declared_shape(&npy_header("(x, 2)")).is_err());
        assert_eq!(declared_shape(b"not an npy"), Ok(None));
        assert!(declared_shape(&npy_header("({(1, {2: 3})}, 2)")).is_err());
        let dict = "{\"descr\": \"<f8\", \"fortran_order\": False, \"shape\": (9, 2)}";
        let mut double = b"\x93NUMPY\x01\x00".to_vec();
        double.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        double.extend_from_slice(dict.as_bytes());
        assert_eq!(declared_shape(&double), Ok(Some((vec![9, 2], 8))));
    }

    fn archive_with(entry: &[u8]) -> Vec<u8> {
        let mut bytes = std::io::Cursor::new(Vec::new());
        {
            let mut zip = zip_writer(&mut bytes);
            zip.start_file("big.npy", Default::default())
                .expect("start entry");
            std::io::Write::write_all(&mut zip, entry).expect("write entry");
            zip.finish().expect("finish zip");
        }
        bytes.into_inner()
    }

    fn zip_writer<W: std::io::Write + Seek>(w: W) -> npyz::zip::ZipWriter<W> {
        npyz::zip::ZipWriter::new(w)
    }

    #[test]
    fn a_header_claiming_a_trillion_elements_is_refused_before_reading() {
        let bytes = archive_with(&npy_header("(1000000, 1000000)"));
        let mut npz = Npz::from_bytes(Path::new("big.npz"), &bytes).expect("a zip");
        let error = npz.read_array("big").expect_err("refused").to_string();
        assert!(error.starts_with("big.npz: array `big` claims shape [1000000, 1000000]"));
        assert!(error.contains("roomlayout::io::limits"), "{error}");
    }

    #[test]
    fn a_shape_whose_product_overflows_is_refused() {
        let bytes = archive_with(&npy_header("(18446744073709551615, 3)"));
        let mut npz = Npz::from_bytes(Path::new("big.npz"), &bytes).expect("a zip");
        assert!(npz.read_array("big").is_err());
    }

    #[test]
    fn a_shape_larger_than_its_entry_is_called_truncated() {
        let mut entry = npy_header("(1000, 3)");
        entry.extend_from_slice(&[0u8; 40]);
        let bytes = archive_with(&entry);
        let mut npz = Npz::from_bytes(Path::new("t.npz"), &bytes).expect("a zip");
        let error = npz.read_array("big").expect_err("refused").to_string();
        assert!(error.contains("truncated or damaged"), "{error}");
    }
}
