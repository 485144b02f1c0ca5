#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! The point renderer offscreen: the CPU time of one frame of static points (uniform
//! write + command encoding; it must not grow with the point count once uploaded), and
//! the upload time of 1 M, 5 M and 10 M points, and the peak memory after them. Run:
//! `cargo bench --bench render`. With `RENDER_ONCE_MILLIONS=N` it instead uploads N
//! million points once, draws them once, and prints both times and the peak memory (the
//! load check of the README: lavapipe's 10 M-point frames take seconds each, so the
//! criterion run at 10 M takes many minutes).

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Mat4, Vec3};
use roomlayout::render::gpu::{ColorMode, DrawList, FrameParams, Palette, PointVertex, Versioned};
use roomlayout::render::headless::Headless;

fn cloud(n: usize) -> Vec<PointVertex> {
    // A 2 × 2 × 2 cube of points, deterministic.
    let side = (n as f64).cbrt().ceil() as usize;
    (0..n)
        .map(|i| {
            let (x, y, z) = (i % side, (i / side) % side, i / (side * side));
            let f = |v: usize| v as f32 / side as f32 * 2.0 - 1.0;
            PointVertex {
                position: [f(x), f(y), f(z)],
                color: [(x * 255 / side) as u8, (y * 255 / side) as u8, 128, 255],
                view_slot: [(i % 5) as u16, (i % 40) as u16],
                confidence: 5.0,
            }
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut gpu = match Headless::new() {
        Ok(g) => g,
        Err(e) => {
            eprintln!("render bench skipped: {e}");
            return;
        }
    };
    eprintln!("adapter: {}", gpu.adapter_name());
    let frame = FrameParams {
        clip_from_world: Mat4::perspective_rh(0.9, 4.0 / 3.0, 0.1, 100.0)
            * Mat4::look_at_rh(Vec3::new(3.0, 2.0, 4.0), Vec3::ZERO, Vec3::Y),
        point_size_px: 2.0,
        min_confidence: 3.0,
        max_confidence: 10.0,
        color_mode: ColorMode::Photo,
        background: [0.0, 0.0, 0.0, 1.0],
    };
    let palette = Versioned::new(1, Palette::default());
    let size = [640, 480];
    if let Some(millions) = std::env::var("RENDER_ONCE_MILLIONS")
        .ok()
        .and_then(|m| m.parse::<usize>().ok())
    {
        let started = Instant::now();
        let points = Versioned::new(1, cloud(millions * 1_000_000));
        let generated = started.elapsed();
        let draw = DrawList {
            points: Some((1, &points)),
            lines: Vec::new(),
            palette: &palette,
        };
        let started = Instant::now();
        gpu.submit(size, &frame, &draw);
        gpu.wait().unwrap();
        let first = started.elapsed();
        let started = Instant::now();
        gpu.submit(size, &frame, &draw);
        gpu.wait().unwrap();
        let second = started.elapsed();
        println!(
            "{millions} M points: generated in {:.2} s; upload and first frame {:.2} s; next frame (no upload) {:.2} s; peak memory {}",
            generated.as_secs_f64(),
            first.as_secs_f64(),
            second.as_secs_f64(),
            peak_memory().unwrap_or_else(|| "unknown".into())
        );
        return;
    }
    let mut group = c.benchmark_group("render");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    for millions in [1usize, 5, 10] {
        let data = cloud(millions * 1_000_000);
        let points = Versioned::new(1, data.clone());
        let draw = DrawList {
            points: Some((millions as u64, &points)),
            lines: Vec::new(),
            palette: &palette,
        };
        gpu.submit(size, &frame, &draw);
        gpu.wait().unwrap();
        group.bench_function(format!("frame cpu {millions}M points"), |b| {
            b.iter_custom(|iterations| {
                let mut cpu = Duration::ZERO;
                for _ in 0..iterations {
                    let started = Instant::now();
                    gpu.submit(size, &frame, &draw);
                    cpu += started.elapsed();
                    gpu.wait().unwrap();
                }
                cpu
            })
        });
        let mut generation = 1;
        group.bench_function(format!("upload {millions}M points"), |b| {
            b.iter_custom(|iterations| {
                let mut cpu = Duration::ZERO;
                for _ in 0..iterations {
                    generation += 1;
                    let fresh = Versioned {
                        generation,
                        data: points.data.clone(),
                    };
                    let draw = DrawList {
                        points: Some((millions as u64, &fresh)),
                        lines: Vec::new(),
                        palette: &palette,
                    };
                    let started = Instant::now();
                    gpu.submit(size, &frame, &draw);
                    gpu.wait().unwrap();
                    cpu += started.elapsed();
                }
                cpu
            })
        });
        group.bench_function(
            format!("frame gpu {millions}M points (lavapipe: CPU rasteriser)"),
            |b| {
                b.iter(|| {
                    gpu.submit(size, &frame, &draw);
                    gpu.wait().unwrap();
                })
            },
        );
    }
    group.finish();
    if let Some(peak) = peak_memory() {
        println!("peak memory (10 M points uploaded and drawn): {peak}");
    }
}

/// The process's peak resident memory (`VmHWM`), as the kernel writes it.
fn peak_memory() -> Option<String> {
    std::fs::read_to_string("/proc/self/status")
        .ok()?
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .map(|s| s.trim().to_string())
}

criterion_group!(benches, bench);
criterion_main!(benches);
