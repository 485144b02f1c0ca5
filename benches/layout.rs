//! Benchmark of f3 (g1 + g2 + assemble) on a 5-view 1280×720 synthetic room with the
//! oracle's default noise, and of the whole run and its evaluation.
//! `cargo bench --bench layout`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // benchmark set-up may fail loudly
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use criterion::{Criterion, criterion_group, criterion_main};
use rayon::prelude::*;
use roomlayout::layout::assemble::assemble;
use roomlayout::layout::merge::merge;
use roomlayout::layout::single_view::{estimate_up, fit_regions, single_view};
use roomlayout::model::MergeMethod;
use roomlayout::model::RunOptions;
use roomlayout::pipeline::run;
use roomlayout::synth::{SynthOptions, generate_scene};

fn f3(c: &mut Criterion) {
    let options = SynthOptions {
        views: 5..=5,
        ..SynthOptions::default()
    };
    let room = generate_scene(7, 1, &options)
        .unwrap()
        .to_room_input()
        .unwrap();
    let output = run(
        &room,
        &RunOptions::default(),
        &|_, _| {},
        &AtomicBool::new(false),
    )
    .unwrap();
    let scene = &output.scene;
    let thresholds = output.thresholds;
    let mut group = c.benchmark_group("layout");
    group.sample_size(20);
    for method in [MergeMethod::Greedy, MergeMethod::Global] {
        group.bench_function(
            format!("g1 + g2 + assemble, 5 views 512x288, {method:?}"),
            |b| {
                b.iter(|| {
                    let fits: Vec<_> = (0..room.views.len())
                        .into_par_iter()
                        .map(|v| fit_regions(scene, v, &output.detections[v], &thresholds).unwrap())
                        .collect();
                    let up = estimate_up(&fits, scene, &thresholds);
                    let views: Vec<_> = fits
                        .into_iter()
                        .enumerate()
                        .map(|(v, f)| {
                            single_view(scene, v, &output.detections[v], f, up, &thresholds)
                        })
                        .collect();
                    let clusters =
                        merge(&views, up, method, &thresholds, Some(&scene.points_world)).unwrap();
                    black_box(assemble(&views, &clusters, scene.scale, &thresholds).unwrap())
                })
            },
        );
    }
    group.bench_function("assemble only (an edit), 5 views", |b| {
        b.iter(|| {
            black_box(assemble(&output.views, &output.clusters, scene.scale, &thresholds).unwrap())
        })
    });
    group.sample_size(10);
    group.bench_function("whole run (oracle, GT poses), 5 views", |b| {
        b.iter(|| {
            black_box(
                run(
                    &room,
                    &RunOptions::default(),
                    &|_, _| {},
                    &AtomicBool::new(false),
                )
                .unwrap(),
            )
        })
    });
    group.finish();
}

criterion_group!(benches, f3);
criterion_main!(benches);
