//! `roomlayout synth`: synthetic rooms with exact ground truth, in the Structured3D format.

use std::path::PathBuf;

use anyhow::Context;
use indicatif::{ProgressBar, ProgressStyle};
use roomlayout::synth::{self, Shape, SynthOptions};

use super::console::Console;
use super::options::parse_size;

/// The arguments of `synth`.
#[derive(clap::Args, Debug)]
pub(super) struct SynthArgs {
    /// Output dataset root (scene_00000, scene_00001, … are written inside).
    #[arg(long)]
    out: PathBuf,
    /// Number of scenes (one room each, or `--rooms` rooms each).
    #[arg(long, default_value_t = 1)]
    scenes: usize,
    /// Rooms per scene: above 1, each scene is a flat of this many rooms side by side
    /// (one storey, closed doors), each photographed on its own with `--views` views.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    rooms: u32,
    /// Seed: the same seed gives the same files.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Views per room: N or MIN..MAX.
    #[arg(long, default_value = "2..5", value_parser = synth::parse_view_range)]
    views: std::ops::RangeInclusive<usize>,
    /// Image size WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x720", value_parser = parse_size)]
    size: (u32, u32),
    /// Focal length in pixels (fx = fy).
    #[arg(long, default_value_t = 762.0)]
    focal: f64,
    /// Footprints to draw from, comma-separated: rectangle,l,u,t,z,cross,stair.
    #[arg(long, value_delimiter = ',', value_parser = parse_shape)]
    shapes: Option<Vec<Shape>>,
    /// Leave the rooms unfurnished.
    #[arg(long)]
    no_furniture: bool,
}

/// Writes the scenes, one room each, with a progress bar.
pub(super) fn synth(args: SynthArgs, console: Console) -> anyhow::Result<()> {
    let SynthArgs {
        out,
        scenes,
        rooms,
        seed,
        views,
        size,
        focal,
        shapes,
        no_furniture,
    } = args;
    let options = SynthOptions {
        views,
        width: size.0,
        height: size.1,
        focal_px: focal,
        furniture: !no_furniture,
        shapes: shapes.unwrap_or_else(|| Shape::ALL.to_vec()),
    };
    let bar = console.progress(ProgressBar::new(scenes as u64));
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} synth [{bar:40}] {pos}/{len} scenes, {elapsed} elapsed, ETA {eta} {msg}",
        )
        .context("progress bar template")?
        .progress_chars("=> "),
    );
    let started = std::time::Instant::now();
    // Each scene written: on the bar, and a line of its own with -v.
    let written = |scene: String| {
        bar.suspend(|| console.detail(format!("wrote {scene}")));
        bar.set_message(format!("last: {scene}"));
    };
    let mut views = 0;
    for index in 0..scenes {
        if rooms > 1 {
            let flat = synth::generate_flat(seed, index, &options, rooms as usize)
                .with_context(|| format!("generating flat {index}"))?;
            flat.write(&out)
                .with_context(|| format!("writing {}", out.join(&flat.scene_name).display()))?;
            let flat_views: usize = flat.rooms.iter().map(|r| r.views.len()).sum();
            views += flat_views;
            written(format!(
                "{} ({rooms} rooms, {flat_views} views)",
                flat.scene_name
            ));
        } else {
            let scene = synth::generate_scene(seed, index, &options)
                .with_context(|| format!("generating scene {index}"))?;
            scene
                .write(&out)
                .with_context(|| format!("writing {}", out.join(&scene.scene_name).display()))?;
            views += scene.views.len();
            written(format!(
                "{} ({}, {} views)",
                scene.scene_name,
                scene.shape.name(),
                scene.views.len()
            ));
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let of_rooms = if rooms > 1 {
        format!(" of {rooms} rooms each")
    } else {
        String::new()
    };
    console.say(format!(
        "wrote {scenes} scene(s){of_rooms}, {views} view(s) to {} in {:.1} s",
        out.display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}

fn parse_shape(text: &str) -> Result<Shape, String> {
    Shape::ALL
        .into_iter()
        .find(|s| s.name() == text.to_lowercase())
        .ok_or_else(|| {
            let names: Vec<&str> = Shape::ALL.iter().map(|s| s.name()).collect();
            format!("`{text}`: expected one of {}", names.join(", "))
        })
}
