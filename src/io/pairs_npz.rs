//! `pairs.npz`: DUSt3R's pairwise output as `numpy.savez` writes it (docs/formats.md):
//! `view1_idx`, `view2_idx` (P,) integers; `pred1_pts3d`, `pred2_pts3d` (P, H, W, 3) float,
//! both in the frame of camera `view1_idx` (OpenCV axes); `pred1_conf`, `pred2_conf`
//! (P, H, W) float (DUSt3R's 1 + exp confidence). Optional: `focal_px` (scalar or (N,)),
//! `gt_world_from_cam` (N, 4, 4) for reporting pose errors.

use std::path::Path;

use npyz::WriterBuilder;

use crate::geom::Pose;
use crate::model::{PairPrediction, Pointmap};
use crate::{Error, Result};

/// The content of a `pairs.npz`.
#[derive(Clone, Debug)]
pub struct PairsFile {
    /// Number of views (one more than the largest view index).
    pub view_count: usize,
    /// The pair predictions, in file order.
    pub pairs: Vec<PairPrediction>,
    /// Known focal lengths per view, if the file has them.
    pub focal_px: Option<Vec<f64>>,
    /// Ground-truth cameras, if the file has them.
    pub gt_world_from_cam: Option<Vec<Pose>>,
}

use super::limits::{MAX_PAIRS, MAX_VIEWS, check_count};
use super::npz::Npz;

/// Reads and checks a `pairs.npz`.
pub fn read_pairs_npz(path: &Path) -> Result<PairsFile> {
    pairs_from_npz(Npz::open(path)?)
}

/// Reads and checks the bytes of a `pairs.npz` (the content of the file at `path`, which
/// names it in errors), as [`read_pairs_npz`] does.
pub fn parse_pairs_npz(path: &Path, bytes: &[u8]) -> Result<PairsFile> {
    pairs_from_npz(Npz::from_bytes(path, bytes)?)
}

fn pairs_from_npz<R: std::io::Read + std::io::Seek>(mut npz: Npz<R>) -> Result<PairsFile> {
    let path = &npz.path().to_path_buf();
    let (s1, first) = npz.required("view1_idx")?;
    let (s2, second) = npz.required("view2_idx")?;
    if s1.len() != 1 || s1 != s2 {
        return Err(Error::format(
            path,
            format!("view1_idx and view2_idx must both have shape (P,), found {s1:?} and {s2:?}"),
        ));
    }
    let p = s1[0] as usize;
    check_count(path, "pairs", p, MAX_PAIRS)?;
    let mut maps = Vec::new();
    for (points_name, conf_name) in [("pred1_pts3d", "pred1_conf"), ("pred2_pts3d", "pred2_conf")] {
        let (ps, points) = npz.required(points_name)?;
        let (cs, conf) = npz.required(conf_name)?;
        if ps.len() != 4 || ps[0] as usize != p || ps[3] != 3 {
            return Err(Error::format(
                path,
                format!("{points_name} must have shape ({p}, H, W, 3), found {ps:?}"),
            ));
        }
        if cs != ps[..3] {
            return Err(Error::format(
                path,
                format!("{conf_name} must have shape {:?}, found {cs:?}", &ps[..3]),
            ));
        }
        maps.push((ps[1] as u32, ps[2] as u32, points, conf));
    }
    let mut pairs = Vec::with_capacity(p);
    let mut view_count = 0;
    for e in 0..p {
        let index = |v: f64, name: &str| -> Result<usize> {
            if v < 0.0 || v.fract() != 0.0 || !v.is_finite() {
                return Err(Error::format(
                    path,
                    format!("{name}[{e}] = {v} is not a view index"),
                ));
            }
            if v >= MAX_VIEWS as f64 {
                return Err(Error::format(
                    path,
                    format!(
                        "{name}[{e}] = {v}: this program reads at most {MAX_VIEWS} views (roomlayout::io::limits)"
                    ),
                ));
            }
            Ok(v as usize)
        };
        let (a, b) = (
            index(first[e], "view1_idx")?,
            index(second[e], "view2_idx")?,
        );
        view_count = view_count.max(a + 1).max(b + 1);
        let pointmap = |k: usize| -> Result<Pointmap> {
            let (h, w, points, conf) = &maps[k];
            let n = (*h as usize) * (*w as usize);
            let pts = points[e * n * 3..(e + 1) * n * 3]
                .chunks_exact(3)
                .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32])
                .collect();
            let confidence = conf[e * n..(e + 1) * n].iter().map(|&c| c as f32).collect();
            let map = Pointmap::new(*w, *h, pts, confidence)?;
            let arrays = [("pred1_pts3d", "pred1_conf"), ("pred2_pts3d", "pred2_conf")][k];
            map.check_finite(&format!(
                "{}: {} / {} of pair {e} (views {a} and {b})",
                path.display(),
                arrays.0,
                arrays.1
            ))?;
            Ok(map)
        };
        pairs.push(PairPrediction {
            first: a,
            second: b,
            points_first: pointmap(0)?,
            points_second: pointmap(1)?,
        });
    }
    let focal_px = match npz.read_array("focal_px")? {
        None => None,
        Some((shape, values)) if shape.is_empty() || shape == [1] => {
            Some(vec![values[0]; view_count])
        }
        Some((shape, values)) if shape == [view_count as u64] => Some(values),
        Some((shape, _)) => {
            return Err(Error::format(
                path,
                format!("focal_px must be a scalar or have shape ({view_count},), found {shape:?}"),
            ));
        }
    };
    let gt_world_from_cam = match npz.read_array("gt_world_from_cam")? {
        None => None,
        Some((shape, values)) => {
            if shape.len() != 3
                || shape[1] != 4
                || shape[2] != 4
                || (shape[0] as usize) < view_count
            {
                return Err(Error::format(
                    path,
                    format!(
                        "gt_world_from_cam must have shape (N ≥ {view_count}, 4, 4), found {shape:?}"
                    ),
                ));
            }
            view_count = shape[0] as usize;
            let poses = values
                .chunks_exact(16)
                .enumerate()
                .map(|(i, m)| {
                    let rows = [
                        [m[0], m[1], m[2], m[3]],
                        [m[4], m[5], m[6], m[7]],
                        [m[8], m[9], m[10], m[11]],
                        [m[12], m[13], m[14], m[15]],
                    ];
                    Pose::from_rows(&rows)
                        .map_err(|e| Error::format(path, format!("gt_world_from_cam[{i}]: {e}")))
                })
                .collect::<Result<Vec<_>>>()?;
            Some(poses)
        }
    };
    Ok(PairsFile {
        view_count,
        pairs,
        focal_px,
        gt_world_from_cam,
    })
}

fn npz_array<T: npyz::Serialize + npyz::AutoSerialize + Copy, W: std::io::Write + std::io::Seek>(
    npz: &mut npyz::npz::NpzWriter<W>,
    path: &Path,
    name: &str,
    shape: &[u64],
    values: impl IntoIterator<Item = T>,
) -> Result<()> {
    let fail = |e: std::io::Error| Error::format(path, format!("writing {name}: {e}"));
    let mut array = npz
        .array::<T>(name, Default::default())
        .map_err(fail)?
        .default_dtype()
        .shape(shape)
        .begin_nd()
        .map_err(fail)?;
    array.extend(values).map_err(fail)?;
    array.finish().map_err(fail)
}

/// Writes `file` as a `pairs.npz` that [`read_pairs_npz`] and `numpy.load` read: indices
/// as int64, points and confidences as float32, `focal_px` and `gt_world_from_cam` (row
/// major 4×4) when known. Written as [`write_atomic`](super::write_atomic) writes: a temporary
/// file beside `path`, flushed to the disk, then renamed.
pub fn write_pairs_npz(path: &Path, file: &PairsFile) -> Result<()> {
    let Some(first) = file.pairs.first() else {
        return Err(Error::format(path, "no pairs to write"));
    };
    let (w, h) = (first.points_first.width, first.points_first.height);
    if let Some(bad) = file.pairs.iter().find(|p| {
        (p.points_first.width, p.points_first.height) != (w, h)
            || (p.points_second.width, p.points_second.height) != (w, h)
    }) {
        return Err(Error::format(
            path,
            format!(
                "pair ({}, {}) is not {w}×{h} like the first; a pairs.npz holds one size",
                bad.first, bad.second
            ),
        ));
    }
    // The arrays' own errors, kept to report them with their names; write_atomic_with
    // reports the temporary file's.
    let mut failure: Option<Error> = None;
    let outcome = super::write_atomic_with(path, |handle| {
        let mut npz = npyz::npz::NpzWriter::new(std::io::BufWriter::new(handle));
        let written = write_arrays(&mut npz, path, file).and_then(|()| {
            npz.zip_writer()
                .finish()
                .map_err(|e| Error::format(path, format!("finishing the archive: {e}")))?
                .into_inner()
                .map_err(|e| Error::io(path, e.into_error()))
                .map(drop)
        });
        written.map_err(|e| {
            let kind = match &e {
                Error::Io { cause, .. } => cause.kind(),
                _ => std::io::ErrorKind::Other,
            };
            let text = e.to_string();
            failure = Some(e);
            std::io::Error::new(kind, text)
        })
    });
    match (outcome, failure) {
        (Ok(()), _) => Ok(()),
        (Err(_), Some(e)) => Err(e),
        (Err(e), None) => Err(e),
    }
}

fn write_arrays<W: std::io::Write + std::io::Seek>(
    npz: &mut npyz::npz::NpzWriter<W>,
    path: &Path,
    file: &PairsFile,
) -> Result<()> {
    let (w, h) = match file.pairs.first() {
        Some(first) => (first.points_first.width, first.points_first.height),
        None => return Err(Error::format(path, "no pairs to write")),
    };
    {
        let p = file.pairs.len() as u64;
        let (hw3, hw) = ([p, h as u64, w as u64, 3], [p, h as u64, w as u64]);
        npz_array(
            npz,
            path,
            "view1_idx",
            &[p],
            file.pairs.iter().map(|e| e.first as i64),
        )?;
        npz_array(
            npz,
            path,
            "view2_idx",
            &[p],
            file.pairs.iter().map(|e| e.second as i64),
        )?;
        for (name, pick) in [("pred1_pts3d", true), ("pred2_pts3d", false)] {
            let values = file.pairs.iter().flat_map(|e| {
                let map = if pick {
                    &e.points_first
                } else {
                    &e.points_second
                };
                map.points.iter().flatten().copied()
            });
            npz_array(npz, path, name, &hw3, values)?;
        }
        for (name, pick) in [("pred1_conf", true), ("pred2_conf", false)] {
            let values = file.pairs.iter().flat_map(|e| {
                let map = if pick {
                    &e.points_first
                } else {
                    &e.points_second
                };
                map.confidence.iter().copied()
            });
            npz_array(npz, path, name, &hw, values)?;
        }
        if let Some(focal) = &file.focal_px {
            npz_array(
                npz,
                path,
                "focal_px",
                &[focal.len() as u64],
                focal.iter().copied(),
            )?;
        }
        if let Some(poses) = &file.gt_world_from_cam {
            let values = poses
                .iter()
                .flat_map(|pose| pose.to_rows().into_iter().flatten());
            npz_array(
                npz,
                path,
                "gt_world_from_cam",
                &[poses.len() as u64, 4, 4],
                values,
            )?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A written pairs file reads back; a NaN point is refused naming the file, the arrays,
    /// the pair and the pixel.
    #[test]
    fn a_nan_point_is_refused_with_the_file_the_pair_and_the_pixel() {
        let map = |fill: f32| Pointmap::new(4, 2, vec![[fill, 0.5, 2.0]; 8], vec![5.0; 8]).unwrap();
        let mut file = PairsFile {
            view_count: 2,
            pairs: vec![PairPrediction {
                first: 0,
                second: 1,
                points_first: map(0.1),
                points_second: map(0.2),
            }],
            focal_px: None,
            gt_world_from_cam: None,
        };
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("pairs.npz");
        write_pairs_npz(&path, &file).unwrap();
        assert_eq!(read_pairs_npz(&path).unwrap().pairs, file.pairs);
        file.pairs[0].points_second.points[6][2] = f32::NAN;
        write_pairs_npz(&path, &file).unwrap();
        let error = read_pairs_npz(&path).unwrap_err().to_string();
        assert!(
            error.starts_with(&path.display().to_string())
                && error.contains("pred2_pts3d / pred2_conf of pair 0 (views 0 and 1)")
                && error.contains("pixel (2, 1) is NaN or infinite"),
            "{error}"
        );
    }
}
