//! Benchmark of the global alignment on complete pair graphs of 2, 3, 5, 10 and 20 views
//! at 512×288 (oracle pairs with the default noise, from a 9 × 7 m room photographed from
//! a circle of cameras), with the peak heap memory the alignment itself allocates.
//! `cargo bench --bench align`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // benchmark set-up may fail loudly
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use roomlayout::align::global::{AlignOptions, align};
use roomlayout::geom::{Intrinsics, Pose};
use roomlayout::infer::PointmapNetwork;
use roomlayout::infer::oracle::Oracle;
use roomlayout::model::OracleOptions;
use roomlayout::model::PairGraph;
use roomlayout::model::PairPrediction;
use roomlayout::synth::{RoomGeometry, SceneParts, Shape, build_scene, camera_looking_at};

/// A value in kB from `/proc/self/status` (Linux), e.g. `VmRSS` or `VmHWM`.
fn status_kib(key: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| {
            l.strip_prefix(key)?
                .trim_start_matches(':')
                .trim()
                .strip_suffix("kB")
        })
        .and_then(|v| v.trim().parse().ok())
}

/// Resets the process's peak resident set size (`VmHWM`) to the current one (Linux).
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

fn pairs_for(views: usize) -> Vec<PairPrediction> {
    let mut geometry = RoomGeometry::new(
        vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(9.0, 0.0),
            DVec2::new(9.0, 7.0),
            DVec2::new(0.0, 7.0),
        ],
        2.8,
    );
    geometry.lights.push(DVec3::new(4.5, 3.5, 2.5));
    let cameras: Vec<Pose> = (0..views)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / views as f64;
            let eye = DVec3::new(4.5 + 1.5 * a.cos(), 3.5 + 1.5 * a.sin(), 1.5);
            let target = DVec3::new(
                4.5 + 5.0 * (a + 0.6).cos(),
                3.5 + 5.0 * (a + 0.6).sin(),
                1.2,
            );
            camera_looking_at(eye, target, 0.0)
        })
        .collect();
    let room = build_scene(SceneParts {
        scene_name: "scene_bench".into(),
        room_id: 1,
        room_type: "bench".into(),
        shape: Shape::Rectangle,
        geometry,
        world_from_local: Pose::IDENTITY,
        local_from_cams: cameras,
        intrinsics: Intrinsics::centred(640, 360, 381.0, 381.0).unwrap(),
        image_seed: 0,
    })
    .unwrap()
    .to_room_input()
    .unwrap();
    let oracle = Oracle::new(&room, OracleOptions::default()).unwrap();
    PairGraph::Complete
        .pairs(views)
        .unwrap()
        .par_iter()
        .map(|&(i, j)| oracle.predict(&room, i, j).unwrap())
        .collect()
}

fn global_alignment(c: &mut Criterion) {
    let mut group = c.benchmark_group("align");
    group.sample_size(10);
    for views in [2usize, 3, 5, 10, 20] {
        let pairs = pairs_for(views);
        let options = AlignOptions::default();
        // Peak resident memory of one alignment above what was resident before it.
        let reset = reset_peak_rss();
        let before = status_kib("VmRSS").unwrap_or(0);
        let result = align(&pairs, views, &options).unwrap();
        let peak = status_kib("VmHWM").unwrap_or(0).saturating_sub(before);
        eprintln!(
            "align {views} views, {} pairs: peak extra resident memory {:.1} MiB{} (the pairs themselves: {:.1} MiB), {} rounds, loss {:.5}",
            pairs.len(),
            peak as f64 / 1024.0,
            if reset {
                ""
            } else {
                " (peak could not be reset)"
            },
            (pairs.len() * 2 * 512 * 288 * 16) as f64 / (1 << 20) as f64,
            result.iterations,
            result.final_loss
        );
        drop(result);
        group.bench_function(
            format!("{views} views, {} pairs, 512x288", pairs.len()),
            |b| b.iter(|| black_box(align(&pairs, views, &options).unwrap())),
        );
    }
    group.finish();
}

criterion_group!(benches, global_alignment);
criterion_main!(benches);
