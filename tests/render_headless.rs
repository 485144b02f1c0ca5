#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The wgpu renderer offscreen (lavapipe in CI): splats land where the camera projects
//! them, depth testing keeps the nearer one, the confidence threshold drops points on the
//! GPU, and data is uploaded once however many frames are drawn.
#![cfg(feature = "gui")]

use glam::{Mat4, Vec3};
use roomlayout::render::gpu::{
    ColorMode, DrawList, FrameParams, LineVertex, Palette, PointVertex, Versioned,
};
use roomlayout::render::headless::Headless;

fn frame(clip_from_world: Mat4, color_mode: ColorMode, min_confidence: f32) -> FrameParams {
    FrameParams {
        clip_from_world,
        point_size_px: 9.0,
        min_confidence,
        max_confidence: 10.0,
        color_mode,
        background: [0.0, 0.0, 0.0, 1.0],
    }
}

fn point(position: [f32; 3], color: [u8; 4], confidence: f32) -> PointVertex {
    PointVertex {
        position,
        color,
        view_slot: [1, 2],
        confidence,
    }
}

#[test]
fn splats_project_depth_test_and_threshold() {
    let mut gpu = Headless::new().expect("a wgpu adapter (lavapipe: mesa-vulkan-drivers)");
    let camera = Mat4::perspective_rh(60f32.to_radians(), 1.0, 0.1, 100.0)
        * Mat4::look_at_rh(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
    // Red near and green far on the view axis; blue to the right, low confidence.
    let points = Versioned::new(
        1,
        vec![
            point([0.0, 0.0, -2.0], [255, 0, 0, 255], 5.0),
            point([0.0, 0.0, -4.0], [0, 255, 0, 255], 5.0),
            point([1.0, 0.0, -2.0], [0, 0, 255, 255], 1.5),
        ],
    );
    let lines = Versioned::new(
        1,
        vec![
            LineVertex {
                position: [-1.0, -0.8, -3.0],
                color: [255, 255, 0, 255],
            },
            LineVertex {
                position: [1.0, -0.8, -3.0],
                color: [255, 255, 0, 255],
            },
        ],
    );
    let palette = Versioned::new(
        1,
        Palette {
            view_colors: vec![[0.0; 4], [1.0, 0.0, 1.0, 1.0]],
            slot_colors: vec![[0.0; 4], [0.0; 4], [0.0, 1.0, 1.0, 1.0]],
        },
    );
    let draw = DrawList {
        points: Some((0, &points)),
        lines: vec![(1, &lines)],
        palette: &palette,
    };
    let size = [101, 101];
    let image = gpu
        .render(size, &frame(camera, ColorMode::Photo, 0.0), &draw)
        .unwrap();
    let at = |img: &image::RgbaImage, x: u32, y: u32| img.get_pixel(x, y).0;
    assert_eq!(
        at(&image, 50, 50),
        [255, 0, 0, 255],
        "the nearer splat wins"
    );
    assert_eq!(at(&image, 10, 10), [0, 0, 0, 255], "background");
    // x = 1 at depth 2 projects to u = 50.5 + 50.5 / tan(30°) / 2 ≈ 94.
    let right = (50.5 + 50.5 / 30f32.to_radians().tan() / 2.0) as u32;
    assert_eq!(at(&image, right, 50), [0, 0, 255, 255]);
    // The line at y = -0.8, depth 3 lies below the centre.
    let line_row = (50.5 + 0.8 / 3.0 * 50.5 / 30f32.to_radians().tan()) as u32;
    let yellow = (line_row - 1..=line_row + 1).any(|y| at(&image, 30, y) == [255, 255, 0, 255]);
    assert!(yellow, "line near row {line_row}");

    // Threshold 2 drops the blue point on the GPU; colour by view and by plane.
    let image = gpu
        .render(size, &frame(camera, ColorMode::View, 2.0), &draw)
        .unwrap();
    assert_eq!(at(&image, right, 50), [0, 0, 0, 255]);
    assert_eq!(at(&image, 50, 50), [255, 0, 255, 255]);
    let image = gpu
        .render(size, &frame(camera, ColorMode::Plane, 2.0), &draw)
        .unwrap();
    assert_eq!(at(&image, 50, 50), [0, 255, 255, 255]);
    // Three frames, one upload per layer.
    assert_eq!(gpu.renderer.upload_count(), 2);
}
