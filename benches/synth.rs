//! Benchmarks of the synthetic room generator: one 5-view 1280×720 room, in memory and
//! written to disk in the Structured3D format. `cargo bench --bench synth`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // benchmark set-up may fail loudly
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use roomlayout::synth::{SynthOptions, generate_scene};

fn five_view_room(c: &mut Criterion) {
    let options = SynthOptions {
        views: 5..=5,
        ..SynthOptions::default()
    };
    let mut group = c.benchmark_group("synth");
    group.sample_size(10);
    let mut index = 0;
    group.bench_function("generate 5-view room 1280x720", |b| {
        b.iter(|| {
            index += 1;
            black_box(generate_scene(7, index, &options).unwrap())
        })
    });
    let dir = tempfile::tempdir().unwrap();
    group.bench_function("generate and write 5-view room 1280x720", |b| {
        b.iter(|| {
            index += 1;
            let scene = generate_scene(7, index, &options).unwrap();
            scene.write(dir.path()).unwrap();
        })
    });
    group.finish();
}

criterion_group!(benches, five_view_room);
criterion_main!(benches);
