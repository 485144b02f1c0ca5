//! Degenerate input to the pipeline's stages: clear errors or documented fallbacks.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::sync::atomic::AtomicBool;

use roomlayout::align::fuse_with_known_poses;
use roomlayout::layout::Thresholds;
use roomlayout::layout::assemble::assemble;
use roomlayout::layout::merge::merge;
use roomlayout::layout::single_view::{RegionFit, fit_regions};
use roomlayout::model::OracleOptions;
use roomlayout::model::RunOptions;
use roomlayout::model::{MergeMethod, PlaneKind, PlaneRegion, RoomInput, Scale, ViewDetections};
use roomlayout::pipeline::{RunOutput, run};
use roomlayout::synth::{SynthOptions, generate_scene};
use roomlayout::{Error, Result};

fn small_room(views: usize) -> RoomInput {
    let options = SynthOptions {
        views: views..=views,
        width: 640,
        height: 360,
        focal_px: 381.0,
        ..SynthOptions::default()
    };
    generate_scene(21, 0, &options)
        .unwrap()
        .to_room_input()
        .unwrap()
}

fn exact_run(room: &RoomInput) -> Result<RunOutput> {
    let options = RunOptions {
        oracle: OracleOptions::exact(0),
        ..RunOptions::default()
    };
    run(room, &options, &|_, _| {}, &AtomicBool::new(false))
}

#[test]
fn a_region_with_fewer_than_three_confident_points_is_rejected_with_a_reason() {
    let room = small_room(2);
    let output = exact_run(&room).unwrap();
    let detections = ViewDetections {
        width: output.detections[0].width,
        height: output.detections[0].height,
        regions: vec![
            PlaneRegion {
                id: 0,
                kind: PlaneKind::Wall,
                score: 1.0,
                pixels: vec![0, 1],
                outside_boxes: false,
            },
            PlaneRegion {
                id: 1,
                kind: PlaneKind::Wall,
                score: 1.0,
                pixels: vec![10_000_000],
                outside_boxes: false,
            },
        ],
    };
    let fits = fit_regions(&output.scene, 0, &detections, &Thresholds::metric()).unwrap();
    match &fits[0] {
        RegionFit::Rejected(r) => assert!(r.reason.contains("at least 3"), "{}", r.reason),
        other => panic!("{other:?}"),
    }
    match &fits[1] {
        RegionFit::Rejected(r) => assert!(r.reason.contains("outside"), "{}", r.reason),
        other => panic!("{other:?}"),
    }
    // Regions of another size than the pointmap: an error.
    let wrong = ViewDetections {
        width: 10,
        height: 10,
        regions: vec![],
    };
    assert!(
        fit_regions(&output.scene, 0, &wrong, &Thresholds::metric())
            .unwrap_err()
            .to_string()
            .contains("10×10")
    );
}

#[test]
fn nan_or_infinite_points_are_errors() {
    let room = small_room(2);
    let mut output = exact_run(&room).unwrap();
    let mut pairs = output.pairs.clone();
    pairs[1].points_second.points[77] = [f32::NAN, 0.0, 1.0];
    let error = fuse_with_known_poses(
        &pairs,
        &output.scene.world_from_cam,
        &output.scene.intrinsics,
    )
    .unwrap_err();
    assert!(error.to_string().contains("NaN or infinite"), "{error}");
    assert!(error.to_string().contains("pair 1"), "{error}");
    output.scene.points_world[0].points[5] = [f32::INFINITY, 0.0, 0.0];
    let error = fit_regions(
        &output.scene,
        0,
        &output.detections[0],
        &Thresholds::metric(),
    )
    .unwrap_err();
    assert!(error.to_string().contains("view 0"), "{error}");
}

#[test]
fn zero_confidence_everywhere_is_an_error() {
    let room = small_room(2);
    let output = exact_run(&room).unwrap();
    let mut pairs = output.pairs.clone();
    pairs[0]
        .points_first
        .confidence
        .iter_mut()
        .for_each(|c| *c = 1.0);
    let error = fuse_with_known_poses(
        &pairs,
        &output.scene.world_from_cam,
        &output.scene.intrinsics,
    )
    .unwrap_err();
    assert!(
        error
            .to_string()
            .contains("no pixel with confidence above 3"),
        "{error}"
    );
}

#[test]
fn a_single_view_is_an_error() {
    let room = small_room(1);
    let error = exact_run(&room).unwrap_err();
    assert!(matches!(error, Error::Invalid(_)));
    assert!(error.to_string().contains("at least 2"), "{error}");
}

#[test]
fn no_wall_at_all_gives_floor_and_ceiling_only() {
    let room = small_room(2);
    let output = exact_run(&room).unwrap();
    let mut views = output.views.clone();
    for v in &mut views {
        v.walls.clear();
    }
    let clusters = merge(
        &views,
        output.up,
        MergeMethod::Greedy,
        &output.thresholds,
        None,
    )
    .unwrap();
    assert!(clusters.segments.is_empty());
    let layout = assemble(&views, &clusters, Scale::Metric, &output.thresholds).unwrap();
    let (walls, floors, ceilings) = layout.counts();
    assert_eq!(walls, 0);
    assert_eq!(floors + ceilings, layout.planes.len());
    assert!(floors == 1 || ceilings == 1);
    assert!(layout.lines.is_empty() && layout.junctions.is_empty());
    // And no view at all is an error.
    assert!(
        merge(
            &[],
            output.up,
            MergeMethod::Global,
            &output.thresholds,
            None
        )
        .is_err()
    );
}

#[test]
fn cancelling_stops_the_run() {
    let room = small_room(2);
    let error = run(
        &room,
        &RunOptions::default(),
        &|_, _| {},
        &AtomicBool::new(true),
    )
    .unwrap_err();
    assert!(matches!(error, Error::Cancelled));
}

/// Runs the pipeline on pair predictions (as `roomlayout run pairs.npz` does).
fn run_pairs(file: roomlayout::io::pairs_npz::PairsFile) -> Result<RunOutput> {
    let room = RoomInput {
        name: "pairs".into(),
        source: None,
        views: Vec::new(),
        ground_truth: None,
    };
    let observer = roomlayout::pipeline::Observer {
        progress: &|_, _| {},
        partial: None,
        notice: None,
    };
    roomlayout::pipeline::run_input(
        &room,
        &roomlayout::io::input::InputSource::Pairs(file),
        &RunOptions::default(),
        &observer,
        &AtomicBool::new(false),
    )
}

/// Pointmaps of 1×1 pixel (a network run on a thumbnail): an error naming the view and the
/// smallest size that works.
#[test]
fn a_one_pixel_pointmap_is_an_error() {
    use roomlayout::model::{PairPrediction, Pointmap};
    let map = |x: f32| Pointmap::new(1, 1, vec![[x, 0.0, 2.0]], vec![5.0]).unwrap();
    let file = roomlayout::io::pairs_npz::PairsFile {
        view_count: 2,
        pairs: vec![
            PairPrediction {
                first: 0,
                second: 1,
                points_first: map(0.0),
                points_second: map(0.5),
            },
            PairPrediction {
                first: 1,
                second: 0,
                points_first: map(0.0),
                points_second: map(-0.5),
            },
        ],
        focal_px: None,
        gt_world_from_cam: None,
    };
    let error = run_pairs(file).unwrap_err().to_string();
    assert!(
        error.starts_with("view 0: planes from pointmap: a 1×1 pointmap is too small"),
        "{error}"
    );
}

/// The same photo twice (a duplicated file): the pipeline runs, and the two views give one
/// layout, the same as the photo's own walls (the pair has no baseline but the points are
/// exact).
#[test]
fn two_identical_photos_give_a_layout() {
    let mut room = small_room(2);
    room.views[1] = room.views[0].clone();
    room.views[1].name = "copy".into();
    match exact_run(&room) {
        Ok(output) => {
            let (walls, floors, _) = output.layout.counts();
            assert!(walls >= 1 && floors == 1, "{walls} walls, {floors} floors");
        }
        Err(error) => panic!("two identical photos: {error}"),
    }
}

/// No floor visible in any view: the layout is assembled from the walls and the ceiling
/// alone, without a floor plane (a documented partial result).
#[test]
fn no_floor_visible_gives_walls_and_ceiling() {
    let room = small_room(2);
    let output = exact_run(&room).unwrap();
    let mut views = output.views.clone();
    for v in &mut views {
        v.floors.clear();
    }
    let clusters = merge(
        &views,
        output.up,
        MergeMethod::Greedy,
        &output.thresholds,
        None,
    )
    .unwrap();
    let layout = assemble(&views, &clusters, Scale::Metric, &output.thresholds).unwrap();
    let (walls, floors, ceilings) = layout.counts();
    assert_eq!(floors, 0);
    assert!(
        walls >= 1 && ceilings == 1,
        "{walls} walls, {ceilings} ceilings"
    );
}

/// Only parallel walls (a corridor seen end-on): they are kept, apart, and no corner
/// joins them (parallel walls never meet).
#[test]
fn walls_all_parallel_give_walls_without_corners_between_them() {
    let room = small_room(2);
    let output = exact_run(&room).unwrap();
    let mut views = output.views.clone();
    let reference = views
        .iter()
        .flat_map(|v| v.walls.iter())
        .next()
        .map(|w| w.fit.plane.normal)
        .unwrap();
    for v in &mut views {
        v.walls
            .retain(|w| w.fit.plane.normal.dot(reference).abs() > 0.99);
    }
    let kept: usize = views.iter().map(|v| v.walls.len()).sum();
    assert!(kept >= 1);
    let clusters = merge(
        &views,
        output.up,
        MergeMethod::Greedy,
        &output.thresholds,
        None,
    )
    .unwrap();
    let layout = assemble(&views, &clusters, Scale::Metric, &output.thresholds).unwrap();
    let walls: Vec<_> = layout
        .planes
        .iter()
        .filter(|p| p.kind == PlaneKind::Wall)
        .collect();
    assert!(!walls.is_empty());
    for a in &walls {
        for b in &walls {
            assert!(a.plane.normal.dot(b.plane.normal).abs() > 0.99);
        }
    }
    // No line joins two walls.
    for line in &layout.lines {
        let kinds = line.planes.map(|p| layout.planes[p].kind);
        assert!(kinds != [PlaneKind::Wall, PlaneKind::Wall], "{line:?}");
    }
}

/// A photo folder with a 0-byte photo, or a truncated one: an error naming the file.
#[test]
fn empty_and_truncated_photos_are_named() {
    let room = small_room(2);
    let dir = tempfile::tempdir().unwrap();
    for (i, view) in room.views.iter().enumerate() {
        view.image
            .save(dir.path().join(format!("{i}.png")))
            .unwrap();
    }
    let empty = dir.path().join("2.png");
    std::fs::write(&empty, b"").unwrap();
    let error = roomlayout::io::input::read_photo_folder(dir.path())
        .unwrap_err()
        .to_string();
    assert!(error.contains("2.png: the file is empty"), "{error}");
    let whole = std::fs::read(dir.path().join("0.png")).unwrap();
    std::fs::write(&empty, &whole[..whole.len() / 2]).unwrap();
    let error = roomlayout::io::input::read_photo_folder(dir.path())
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("2.png: cannot read or write image"),
        "{error}"
    );
}
