//! What `run` reads: its inputs (a folder, files, patterns), a clip's frames, and the
//! focal lengths `--focal` gives.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use anyhow::Context;
use roomlayout::io::input::{
    InputKind, InputSource, is_photo, open_as, open_input, read_photo_files,
};
use roomlayout::model::RoomInput;

use super::FramesBy;
use crate::cli::console::Console;

/// The input of `run`: a room, a `pairs.npz` or a reference cache (read as `kind` when
/// given), or several photo files (a pattern among them expanded); the demo room when
/// `inputs` is empty.
pub(super) fn load_as(
    inputs: &[PathBuf],
    kind: Option<InputKind>,
) -> anyhow::Result<(RoomInput, InputSource)> {
    let inputs = expand_patterns(inputs)?;
    match inputs.as_slice() {
        [] => Ok((roomlayout::synth::demo_room()?, InputSource::Photos)),
        [path] if path.is_dir() || kind.is_some() => {
            let opened = match kind {
                Some(kind) => open_as(path, kind)?,
                None => open_input(path)?,
            };
            Ok((opened.room, opened.source))
        }
        [path] if !is_photo(path) => {
            let opened = open_input(path)?;
            Ok((opened.room, opened.source))
        }
        photos => {
            if kind.is_some() {
                anyhow::bail!(
                    "--input-as reads one folder; {} photo files are read as photos already",
                    photos.len()
                );
            }
            let room = read_photo_files(photos, &AtomicBool::new(false))?;
            Ok((room, InputSource::Photos))
        }
    }
}

/// `count` photos of the one photo folder in `inputs`, in name order: evenly spaced, or
/// by photo similarity ([`roomlayout::model::keyframes`]).
pub(super) fn pick_frames(
    inputs: &[PathBuf],
    count: usize,
    by: FramesBy,
    console: &Console,
) -> anyhow::Result<RoomInput> {
    let [folder] = inputs else {
        anyhow::bail!("--frames N picks photos from one folder; give one folder of photos");
    };
    anyhow::ensure!(
        count >= 2,
        "--frames {count}: a room needs at least 2 photos"
    );
    anyhow::ensure!(
        folder.is_dir(),
        "{}: --frames N picks photos from a folder of photos",
        folder.display()
    );
    let all = roomlayout::io::input::photo_paths(folder)?;
    anyhow::ensure!(
        all.len() >= 2,
        "{}: expected at least two photos (*.jpg, *.jpeg, *.png), found {}",
        folder.display(),
        all.len()
    );
    let picked = match by {
        FramesBy::Stride => evenly_spaced(all.len(), count),
        FramesBy::Similarity => by_similarity(&all, count)?,
    };
    let paths: Vec<PathBuf> = picked.iter().map(|&i| all[i].clone()).collect();
    let how = match by {
        FramesBy::Stride => "evenly spaced",
        FramesBy::Similarity => "each unlike the last one picked",
    };
    console.say(format!(
        "frames: {} of the {} photos of {} (one in {:.1}, {how})",
        paths.len(),
        all.len(),
        folder.display(),
        all.len() as f64 / paths.len() as f64
    ));
    let names: Vec<String> = paths
        .iter()
        .map(|p| {
            p.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        })
        .collect();
    console.detail(format!("  picked: {}", names.join(", ")));
    Ok(read_photo_files(&paths, &AtomicBool::new(false))?)
}

/// `count` of the photos at `paths` (a clip's frames, in order) picked by their
/// similarity: each photo is read and described once (in parallel), then dropped.
fn by_similarity(paths: &[PathBuf], count: usize) -> anyhow::Result<Vec<usize>> {
    use rayon::prelude::*;
    let descriptors = paths
        .par_iter()
        .map(|path| {
            let (photo, _) = roomlayout::io::read_photo(path)?;
            Ok(roomlayout::infer::descriptor::describe_photo(&photo))
        })
        .collect::<roomlayout::Result<Vec<_>>>()?;
    let similarity = roomlayout::infer::descriptor::similarities(&descriptors)?;
    Ok(roomlayout::model::keyframes(
        &similarity,
        paths.len(),
        count,
    )?)
}

/// `count` indices into `0..len`, evenly spaced with the first and the last (all of
/// them when `count ≥ len`).
fn evenly_spaced(len: usize, count: usize) -> Vec<usize> {
    if count >= len {
        return (0..len).collect();
    }
    let mut picked: Vec<usize> = (0..count)
        .map(|i| ((i * (len - 1)) as f64 / (count - 1) as f64).round() as usize)
        .collect();
    picked.dedup();
    picked
}

/// Each input that does not exist and holds a pattern character (`*`, `?`, `[`) replaced
/// by the files it matches, sorted by name (as a shell expands it, for a shell that does
/// not, or a quoted pattern); a pattern that matches nothing is an error naming it.
fn expand_patterns(inputs: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut expanded = Vec::new();
    for input in inputs {
        let text = input.to_string_lossy();
        if input.exists() || !text.contains(['*', '?', '[']) {
            expanded.push(input.clone());
            continue;
        }
        let mut matched: Vec<PathBuf> = glob::glob(&text)
            .with_context(|| format!("{text}: not a valid file pattern"))?
            .collect::<Result<_, _>>()
            .with_context(|| format!("{text}: a match could not be read"))?;
        if matched.is_empty() {
            anyhow::bail!("{text}: no file matches this pattern");
        }
        matched.sort();
        expanded.extend(matched);
    }
    Ok(expanded)
}

/// Sets every photo's focal prior from `--focal`: a number of pixels for all, or a file of
/// `NAME PX` lines (NAME a photo's file name or stem), which must name every photo.
pub(super) fn set_focal_priors(room: &mut RoomInput, focal: &str) -> anyhow::Result<()> {
    use roomlayout::model::{FocalPrior, FocalPriorKind};
    let valid = |px: f64| px.is_finite() && px > 0.0;
    if let Ok(px) = focal.parse::<f64>() {
        anyhow::ensure!(
            valid(px),
            "--focal {focal}: expected a focal length in pixels above 0"
        );
        for view in &mut room.views {
            view.focal_prior = Some(FocalPrior {
                focal_px: px,
                kind: FocalPriorKind::Given,
            });
        }
        return Ok(());
    }
    let path = std::path::Path::new(focal);
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("--focal {focal}: neither a number nor a readable file"))?;
    let mut given: Vec<(String, f64)> = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let parsed = line
            .rsplit_once(char::is_whitespace)
            .and_then(|(name, px)| Some((name.trim().to_owned(), px.parse::<f64>().ok()?)))
            .filter(|(name, px)| !name.is_empty() && valid(*px));
        let Some(entry) = parsed else {
            anyhow::bail!(
                "{}: line {}: expected `NAME PX` (a photo and its focal length in pixels), found `{line}`",
                path.display(),
                number + 1
            );
        };
        given.push(entry);
    }
    for view in &mut room.views {
        let stem_of = |name: &str| {
            std::path::Path::new(name)
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
        };
        let found = given
            .iter()
            .find(|(name, _)| *name == view.name || stem_of(name).as_deref() == Some(&view.name));
        let Some(&(_, px)) = found else {
            anyhow::bail!(
                "{}: no focal length for photo `{}`",
                path.display(),
                view.name
            );
        };
        view.focal_prior = Some(FocalPrior {
            focal_px: px,
            kind: FocalPriorKind::Given,
        });
    }
    Ok(())
}
