#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! `roomlayout render`'s two halves on the demo room: opening and running the pipeline, and
//! drawing one picture of the panels offscreen (a new device, three egui passes, the 3D
//! callbacks, read-back), for one panel and for the 2×2 grid at 1280×800.
//! Run: `cargo bench --bench render_panels`.

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use roomlayout::app::Tab;
use roomlayout::app::headless::{Picture, PictureOptions, open_and_run, render_pictures};
use roomlayout::model::RunOptions;

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("render command");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(20));
    group.bench_function("open and run the demo room", |b| {
        b.iter(|| open_and_run(None, &RunOptions::default(), &|_, _| {}).unwrap())
    });
    let mut state = open_and_run(None, &RunOptions::default(), &|_, _| {}).unwrap();
    let options = PictureOptions {
        size_pt: [1280.0, 800.0],
        scale: 1.0,
        camera: None,
        settings: Default::default(),
    };
    if let Err(e) = render_pictures(&mut state, &[Picture::Grid], &options) {
        eprintln!("render bench skipped: {e}");
        return;
    }
    for picture in [
        Picture::Panel(Tab::Birdseye),
        Picture::Panel(Tab::Pointmap),
        Picture::Grid,
    ] {
        group.bench_function(format!("draw {} 1280x800", picture.name()), |b| {
            b.iter(|| render_pictures(&mut state, &[picture], &options).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
