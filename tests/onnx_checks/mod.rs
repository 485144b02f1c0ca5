#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! The ONNX path on the tiny test models (tools/make_test_models.py), for one runtime:
//! shared by `onnx_tract.rs` and `onnx_native.rs`, which run in processes of their own
//! because a process holds one runtime.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use glam::DVec3;
use roomlayout::infer::PointmapNetwork;
use roomlayout::infer::onnx::pointmap::OnnxPointmapNetwork;
use roomlayout::model::{Backend, PairGraph, RunOptions};
use roomlayout::model::{OnnxModels, OnnxOptions, PointmapModelFiles, RuntimeChoice};
use roomlayout::model::{PlaneKind, RoomInput, View};
use roomlayout::pipeline::{Observer, RunOutput, run_observed};

pub fn model(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/models")
        .join(name)
}

pub fn options(runtime: RuntimeChoice) -> OnnxOptions {
    OnnxOptions {
        runtime,
        ..OnnxOptions::default()
    }
}

fn pair_files() -> PointmapModelFiles {
    PointmapModelFiles::Pair {
        model: model("pointmap_pair.onnx"),
    }
}

fn split_files() -> PointmapModelFiles {
    PointmapModelFiles::Split {
        encoder: model("pointmap_encoder.onnx"),
        decoder: model("pointmap_decoder.onnx"),
    }
}

/// The whole pipeline on `room` with the test pointmap model (and `detector`, if given).
fn run_onnx(room: &RoomInput, detector: Option<PathBuf>, runtime: RuntimeChoice) -> RunOutput {
    let run_options = RunOptions {
        backend: Backend::Onnx(OnnxModels {
            pointmap: pair_files(),
            detector,
            options: options(runtime),
        }),
        ..RunOptions::default()
    };
    let observer = Observer {
        progress: &|_, _| {},
        partial: None,
        notice: None,
    };
    run_observed(room, &run_options, &observer, &AtomicBool::new(false)).unwrap()
}

/// A room of photos with a red channel that varies per pixel and per view.
pub fn photo_room(width: u32, height: u32, views: usize) -> RoomInput {
    RoomInput {
        name: "photos".into(),
        source: None,
        views: (0..views)
            .map(|v| View {
                name: format!("{v}"),
                image: image::RgbImage::from_fn(width, height, |x, y| {
                    image::Rgb([((x * 7 + y * 3 + v as u32 * 40) % 256) as u8, 120, 60])
                }),
                file: None,
                intrinsics: None,
                ground_truth: None,
                focal_prior: None,
                known_camera: None,
                sensor_depth: None,
            })
            .collect(),
        ground_truth: None,
    }
}

/// The model is loaded and described; its confidence is 5 + the preprocessed red channel,
/// which at 512×288 (no resize, no crop) is exactly (r/255 − 0.5)/0.5 of the photo.
pub fn preprocessing_reaches_the_model(runtime: RuntimeChoice) {
    let network = OnnxPointmapNetwork::load(&pair_files(), &options(runtime)).unwrap();
    assert!(
        network.describe().contains("dynamic batch"),
        "{}",
        network.describe()
    );
    let room = photo_room(512, 288, 2);
    let pairs = network
        .predict_pairs(&room, &[(0, 1), (1, 0)], &|_| {}, &AtomicBool::new(false))
        .unwrap();
    assert_eq!(pairs.len(), 2);
    for p in &pairs {
        for (view, map) in [(p.first, &p.points_first), (p.second, &p.points_second)] {
            assert_eq!((map.width, map.height), (512, 288));
            for (i, c) in map.confidence.iter().enumerate() {
                let (x, y) = ((i % 512) as u32, (i / 512) as u32);
                let r = room.views[view].image.get_pixel(x, y).0[0] as f32;
                let expected = 5.0 + (r / 255.0 - 0.5) / 0.5;
                assert!(
                    (c - expected).abs() < 1e-5,
                    "view {view} ({x}, {y}): {c} vs {expected}"
                );
            }
        }
    }
    // The box room: the centre pixel looks at the back wall 4 units away.
    let centre = pairs[0].points_first.points[144 * 512 + 256];
    assert!(
        (centre[2] - 4.0).abs() < 1e-5 && centre[0].abs() < 1e-5,
        "{centre:?}"
    );
    // A 1280×720 photo becomes 512×288; a 520×300 one is resized to 512×295 and cropped to
    // 512×288 (3 rows off the top): a uniform photo stays uniform through both.
    for (w, h) in [(1280, 720), (520, 300)] {
        let mut room = photo_room(w, h, 2);
        for v in &mut room.views {
            v.image = image::RgbImage::from_pixel(w, h, image::Rgb([204, 0, 0]));
        }
        let p = network.predict(&room, 0, 1).unwrap();
        assert_eq!((p.points_first.width, p.points_first.height), (512, 288));
        let expected = 5.0 + (204.0 / 255.0 - 0.5) / 0.5;
        assert!(
            p.points_first
                .confidence
                .iter()
                .all(|c| (c - expected).abs() < 2e-3)
        );
    }
    // A portrait photo among landscapes: 360×640 beside 640×360 is resized to 512 wide
    // (512×910) and its middle 288 rows kept (rows 311..599, photo rows 218.7..421.2), so
    // a photo red only in rows 200..440 reaches the network all red, at the landscape's
    // 512×288, and the crop is in the room's geometry.
    let mut mixed = photo_room(640, 360, 2);
    mixed.views[1].image = image::RgbImage::from_fn(360, 640, |_, y| {
        image::Rgb([if (200..440).contains(&y) { 255 } else { 0 }, 0, 0])
    });
    let p = network.predict(&mixed, 0, 1).unwrap();
    assert_eq!((p.points_second.width, p.points_second.height), (512, 288));
    assert!(
        p.points_second
            .confidence
            .iter()
            .all(|c| (c - 6.0).abs() < 2e-3),
        "the cropped rows are not all red"
    );
    let portrait = mixed.network_geometry(1).unwrap();
    assert_eq!((portrait.crop_x, portrait.crop_y), (0.0, 311.0));
}

/// The split form (encoder once per photo, then the decoder per pair) gives what the single
/// graph gives.
pub fn split_matches_single(runtime: RuntimeChoice) {
    let room = photo_room(512, 288, 3);
    // (1, 0) needs no photo beyond the first pair's, so the split form decodes it before
    // (1, 2); the results still come back in this order.
    let pairs = [(0, 1), (1, 2), (1, 0), (2, 0)];
    let single = OnnxPointmapNetwork::load(&pair_files(), &options(runtime))
        .unwrap()
        .predict_pairs(&room, &pairs, &|_| {}, &AtomicBool::new(false))
        .unwrap();
    // Without and with the encoder on its own thread: the same predictions, progress and
    // cancelling.
    for overlap_encoder in [false, true] {
        let split = OnnxPointmapNetwork::load(
            &split_files(),
            &OnnxOptions {
                overlap_encoder,
                ..options(runtime)
            },
        )
        .unwrap();
        split_form_checks(&split, &room, &pairs, &single);
    }
    // The one-graph model has no encoder of its own: the pixels describe its photos.
    let one_graph = OnnxPointmapNetwork::load(&pair_files(), &options(runtime)).unwrap();
    assert!(
        one_graph
            .encode_and_describe(&room, &|_| {}, &AtomicBool::new(false))
            .unwrap()
            .is_none()
    );
}

fn split_form_checks(
    split: &OnnxPointmapNetwork,
    room: &RoomInput,
    pairs: &[(usize, usize)],
    single: &[roomlayout::model::PairPrediction],
) {
    assert!(
        split.describe().contains("encoder + decoder"),
        "{}",
        split.describe()
    );
    let fractions = std::sync::Mutex::new(Vec::new());
    let predictions = split
        .predict_pairs(
            room,
            pairs,
            &|f| fractions.lock().unwrap().push(f),
            &AtomicBool::new(false),
        )
        .unwrap();
    assert_eq!(single, predictions);
    let order: Vec<(usize, usize)> = predictions.iter().map(|p| (p.first, p.second)).collect();
    assert_eq!(order, pairs);
    // One report per network run: 3 encodings and 2 batches of 2 pairs, rising to 1.
    let fractions = fractions.into_inner().unwrap();
    assert_eq!(fractions.len(), 5, "{fractions:?}");
    assert!(fractions.windows(2).all(|w| w[0] < w[1]), "{fractions:?}");
    assert_eq!(fractions.last(), Some(&1.0));

    // The encoder once per photo, with a descriptor from its tokens for the pair graph:
    // unit vectors, one per photo, equal for equal photos; decoding on those encodings
    // gives the same predictions, reporting only the decoder's runs after them.
    let mut twin = room.clone();
    twin.views.push(room.views[0].clone());
    let described = std::sync::Mutex::new(Vec::new());
    let (encoded, descriptors) = split
        .encode_and_describe(
            &twin,
            &|f| described.lock().unwrap().push(f),
            &AtomicBool::new(false),
        )
        .unwrap()
        .expect("a split graph describes its photos");
    assert_eq!(descriptors.len(), twin.views.len());
    assert_eq!(described.into_inner().unwrap().last(), Some(&1.0));
    for d in &descriptors {
        let norm = d.0.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() < 1e-4, "{norm}");
    }
    assert_eq!(descriptors[0], descriptors[3]);
    let similar = roomlayout::infer::descriptor::similarities(&descriptors).unwrap();
    assert!((similar[3] - 1.0).abs() < 1e-4, "{similar:?}");
    let mut streamed: Vec<Option<roomlayout::model::PairPrediction>> = vec![None; pairs.len()];
    let decoder_reports = std::sync::Mutex::new(0usize);
    split
        .predict_pairs_into(
            &twin,
            pairs,
            Some(encoded),
            &|_| *decoder_reports.lock().unwrap() += 1,
            &AtomicBool::new(false),
            &mut |k, p| {
                streamed[k] = Some(p);
                Ok(())
            },
        )
        .unwrap();
    let streamed: Vec<_> = streamed.into_iter().map(Option::unwrap).collect();
    assert_eq!(streamed, single);
    // 2 batches of 2 pairs: no photo encoded again.
    assert_eq!(decoder_reports.into_inner().unwrap(), 2);

    // Cancelled before it starts: nothing runs, and the error says so.
    let cancelled = split.predict_pairs(room, pairs, &|_| {}, &AtomicBool::new(true));
    assert!(
        matches!(cancelled, Err(roomlayout::Error::Cancelled)),
        "{cancelled:?}"
    );
    // Cancelled after the first encoding: nothing more is reported.
    let cancel = AtomicBool::new(false);
    let runs = std::sync::atomic::AtomicUsize::new(0);
    let cancelled = split.predict_pairs(
        room,
        pairs,
        &|_| {
            runs.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            cancel.store(true, std::sync::atomic::Ordering::SeqCst);
        },
        &cancel,
    );
    assert!(
        matches!(cancelled, Err(roomlayout::Error::Cancelled)),
        "{cancelled:?}"
    );
    assert_eq!(runs.load(std::sync::atomic::Ordering::SeqCst), 1);
    // Photos of two aspect ratios run together, each at the one network size.
    let mut mixed = photo_room(640, 360, 2);
    mixed.views[1].image = image::RgbImage::new(480, 640);
    let predicted = split
        .predict_pairs(&mixed, &[(0, 1)], &|_| {}, &AtomicBool::new(false))
        .unwrap();
    let second = &predicted[0].points_second;
    assert_eq!((second.width, second.height), (512, 288));
    // A pair naming a view the room lacks is refused with the view named.
    let bad = split.predict_pairs(room, &[(0, 7)], &|_| {}, &AtomicBool::new(false));
    let message = bad.unwrap_err().to_string();
    assert!(
        message.contains("view 7") && message.contains("3 views"),
        "{message}"
    );
}

/// Load → preprocess → run → regions from the pointmaps → align → layout: the test model's
/// box room (floor, ceiling, three walls) comes out, in its proportions.
pub fn whole_path(runtime: RuntimeChoice) {
    let room = photo_room(640, 360, 3);
    let output = run_onnx(&room, None, runtime);
    assert_eq!(
        output.layout.counts(),
        (3, 1, 1),
        "{:?}",
        output.layout.counts()
    );
    assert_eq!(output.pairs.len(), 6);
    // The world is a camera's frame (all three cameras coincide): normals into the room.
    let plane = |kind: PlaneKind, normal: DVec3| {
        output
            .layout
            .planes
            .iter()
            .find(|p| p.kind == kind && p.plane.normal.angle_between(normal).to_degrees() < 2.0)
            .unwrap_or_else(|| {
                panic!(
                    "no {kind:?} with normal {normal}: {:?}",
                    output
                        .layout
                        .planes
                        .iter()
                        .map(|p| (p.kind, p.plane))
                        .collect::<Vec<_>>()
                )
            })
            .plane
    };
    let floor = plane(PlaneKind::Floor, DVec3::NEG_Y);
    let ceiling = plane(PlaneKind::Ceiling, DVec3::Y);
    let left = plane(PlaneKind::Wall, DVec3::X);
    let right = plane(PlaneKind::Wall, DVec3::NEG_X);
    let back = plane(PlaneKind::Wall, DVec3::NEG_Z);
    // Distances from the camera in the model's proportions 1.4 : 1.3 : 2.0 : 2.5 : 4.0.
    let unit = back.offset.abs() / 4.0;
    for (p, d) in [(floor, 1.4), (ceiling, 1.3), (left, 2.0), (right, 2.5)] {
        assert!(
            (p.offset.abs() / unit - d).abs() < 0.03 * d,
            "{p:?}: {} vs {d}",
            p.offset.abs() / unit
        );
    }
    // The split model on a `similar-K` graph: the photos compared by the encoder's outputs
    // (each encoded once), the pairs streamed into the pair store; the same room comes out.
    let split_options = RunOptions {
        backend: Backend::Onnx(OnnxModels {
            pointmap: split_files(),
            detector: None,
            options: options(runtime),
        }),
        pairs: PairGraph::Similar(1),
        ..RunOptions::default()
    };
    let observer = Observer {
        progress: &|_, _| {},
        partial: None,
        notice: None,
    };
    let split = run_observed(&room, &split_options, &observer, &AtomicBool::new(false)).unwrap();
    let graph = split.pair_graph.as_ref().unwrap();
    assert_eq!(graph.graph, PairGraph::Similar(1));
    assert_eq!(split.pairs.len(), graph.pairs.len());
    assert_eq!(split.layout.counts(), (3, 1, 1));

    // A portrait photo among two landscapes: the same box room, and its camera exported
    // at the whole portrait photo (its principal point at the photo's centre, within the
    // resize's rounding; the same focal length as the landscapes' at the network's size).
    let mut mixed = photo_room(640, 360, 3);
    mixed.views[2].image = image::RgbImage::from_fn(360, 640, |x, y| {
        image::Rgb([((x * 5 + y * 3) % 256) as u8, 90, 30])
    });
    let output = run_onnx(&mixed, None, runtime);
    assert_eq!(output.layout.counts(), (3, 1, 1));
    let photo_k = roomlayout::io::export::photo_intrinsics(&mixed, &output.scene).unwrap();
    let (landscape, portrait) = (photo_k[0], photo_k[2]);
    assert_eq!((portrait.width, portrait.height), (360, 640));
    assert!(
        (portrait.cx - 180.0).abs() < 1.0 && (portrait.cy - 320.0).abs() < 1.0,
        "{portrait:?}"
    );
    let network_fx = |k: &roomlayout::geom::Intrinsics, scale: f64| k.fx * scale;
    let (a, b) = (
        network_fx(&landscape, 0.8),
        network_fx(&portrait, 512.0 / 360.0),
    );
    assert!((a - b).abs() < 0.02 * a, "{landscape:?} {portrait:?}");
}

/// Models with other names, ranks or dtypes, or without an output, are refused with what
/// was expected and how to fix it.
pub fn wrong_models_are_refused(runtime: RuntimeChoice) {
    let inputs = "expected inputs img1 (float32, rank 4), img2 (float32, rank 4)";
    let outputs = "expected outputs pts3d1 (float32, rank 4), conf1 (float32, rank 3)";
    let cases = [
        ("wrong_names.onnx", "unexpected input `x1`", inputs),
        ("wrong_rank.onnx", "input `img1` has rank 3", inputs),
        ("wrong_dtype.onnx", "input `img1` is int64", inputs),
        ("missing_output.onnx", "no output `conf1`", outputs),
    ];
    for (name, problem, listing) in cases {
        let files = PointmapModelFiles::Pair { model: model(name) };
        let error = match OnnxPointmapNetwork::load(&files, &options(runtime)) {
            Ok(_) => panic!("{name} was accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            error.contains(name) && error.contains(problem),
            "{name}: {error}"
        );
        assert!(error.contains(listing), "{error}");
        assert!(error.contains("tools/export_pointmap_onnx.py"), "{error}");
    }
    let error = match OnnxPointmapNetwork::load(
        &PointmapModelFiles::Pair {
            model: model("no-such.onnx"),
        },
        &options(runtime),
    ) {
        Ok(_) => panic!("a missing file was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        error.contains("no-such.onnx") && error.contains("no such model file"),
        "{error}"
    );
    // A decoder that does not take the encoder's outputs.
    let files = PointmapModelFiles::Split {
        encoder: model("pointmap_encoder.onnx"),
        decoder: model("pointmap_pair.onnx"),
    };
    let error = match OnnxPointmapNetwork::load(&files, &options(runtime)) {
        Ok(_) => panic!("a mismatched decoder was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(error.contains("feat1") && error.contains("pos2"), "{error}");
}

/// The detector's heads are decoded into the boxes the test model encodes (feature pixels
/// × 4 × photo width / 640), and its boxes, not the pointmaps alone, make the regions:
/// the back and left walls and the floor, and no right wall; the ceiling, which no box
/// took and no other box gave, comes from the pointmap as a plane no box took.
pub fn detector_drives_the_regions(runtime: RuntimeChoice) {
    use roomlayout::infer::onnx::detector::OnnxDetector;
    let detector = OnnxDetector::load(&model("detector.onnx"), &options(runtime)).unwrap();
    let room = photo_room(640, 360, 3);
    let boxes = detector.detect_boxes(&room.views[0].image).unwrap();
    let mut found: Vec<(PlaneKind, [f64; 4])> = boxes.iter().map(|b| (b.kind, b.rect_px)).collect();
    found.sort_by(|a, b| a.1[0].total_cmp(&b.1[0]).then(a.1[1].total_cmp(&b.1[1])));
    assert_eq!(
        found,
        vec![
            (PlaneKind::Wall, [0.0, 0.0, 128.0, 360.0]),
            (PlaneKind::Floor, [0.0, 312.0, 640.0, 360.0]),
            (PlaneKind::Wall, [128.0, 56.0, 560.0, 312.0]),
        ]
    );
    // A 1280×720 photo: the same boxes, twice as large.
    let big = photo_room(1280, 720, 1);
    let boxes = detector.detect_boxes(&big.views[0].image).unwrap();
    assert!(
        boxes
            .iter()
            .any(|b| b.rect_px == [256.0, 112.0, 1120.0, 624.0]),
        "{boxes:?}"
    );
    let output = run_onnx(&room, Some(model("detector.onnx")), runtime);
    assert_eq!(
        output.layout.counts(),
        (2, 1, 1),
        "{:?}",
        output.layout.counts()
    );
    let mut unboxed_ceilings = 0;
    for (index, view) in output.detections.iter().enumerate() {
        let boxed = view.regions.iter().filter(|r| !r.outside_boxes).count();
        assert_eq!(boxed, 3, "view {index}: {} regions", view.regions.len());
        let unboxed: Vec<PlaneKind> = view
            .regions
            .iter()
            .filter(|r| r.outside_boxes)
            .map(|r| r.kind)
            .collect();
        // Only the ceiling is outside every box; a view that sees little of it may lack it.
        assert!(
            unboxed.iter().all(|kind| *kind == PlaneKind::Ceiling),
            "view {index}: {unboxed:?}"
        );
        unboxed_ceilings += unboxed.len();
    }
    assert!(unboxed_ceilings >= 1);
    // A pointmap model given as the detector is refused with the detector's signature.
    let error = match OnnxDetector::load(&model("pointmap_pair.onnx"), &options(runtime)) {
        Ok(_) => panic!("accepted"),
        Err(e) => e.to_string(),
    };
    assert!(
        error.contains("unexpected input `img1`")
            && error.contains("expected inputs image (float32, rank 4)"),
        "{error}"
    );
}

/// `tests/models/dust3r_small/` (tools/make_architecture_fixture.py): DUSt3R's real
/// architecture, tiny and random, exported in both forms, with DUSt3R's own PyTorch forward
/// on two photos. Both forms, from the photos, give PyTorch's pointmaps and confidences on
/// every sampled pixel, to `tolerance` of each output's largest magnitude.
pub fn real_architecture_matches_pytorch(runtime: RuntimeChoice, tolerance: f64) {
    let dir = model("dust3r_small");
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap();
    let stride = expected["stride"].as_u64().unwrap() as usize;
    let room = RoomInput {
        name: "dust3r_small".into(),
        source: None,
        views: (0..2)
            .map(|v| View {
                name: format!("photo{v}"),
                image: image::open(dir.join(format!("photo{v}.png")))
                    .unwrap()
                    .to_rgb8(),
                file: None,
                intrinsics: None,
                ground_truth: None,
                focal_prior: None,
                known_camera: None,
                sensor_depth: None,
            })
            .collect(),
        ground_truth: None,
    };
    let pairs: Vec<(usize, usize)> = expected["pairs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            (
                p["first"].as_u64().unwrap() as usize,
                p["second"].as_u64().unwrap() as usize,
            )
        })
        .collect();
    let forms = [
        PointmapModelFiles::Pair {
            model: dir.join("pointmap.onnx"),
        },
        PointmapModelFiles::Split {
            encoder: dir.join("pointmap_encoder.onnx"),
            decoder: dir.join("pointmap_decoder.onnx"),
        },
    ];
    for files in forms {
        let network = OnnxPointmapNetwork::load(&files, &options(runtime)).unwrap();
        let predictions = network
            .predict_pairs(&room, &pairs, &|_| {}, &AtomicBool::new(false))
            .unwrap();
        for (prediction, want) in predictions
            .iter()
            .zip(expected["pairs"].as_array().unwrap())
        {
            for (map, points, conf) in [
                (&prediction.points_first, "pts3d1", "conf1"),
                (&prediction.points_second, "pts3d2", "conf2"),
            ] {
                let want_points: Vec<[f64; 3]> =
                    serde_json::from_value(want[points].clone()).unwrap();
                let want_conf: Vec<f64> = serde_json::from_value(want[conf].clone()).unwrap();
                let (w, h) = (map.width as usize, map.height as usize);
                let sampled: Vec<usize> = (0..h)
                    .step_by(stride)
                    .flat_map(|y| (0..w).step_by(stride).map(move |x| y * w + x))
                    .collect();
                assert_eq!(sampled.len(), want_points.len(), "{files:?} {points}");
                // Each output's values at the sampled pixels against PyTorch's, to
                // `tolerance` of its largest magnitude.
                let got_points: Vec<f64> = sampled
                    .iter()
                    .flat_map(|&k| map.points[k].map(f64::from))
                    .collect();
                let got_conf: Vec<f64> = sampled
                    .iter()
                    .map(|&k| f64::from(map.confidence[k]))
                    .collect();
                let want_points: Vec<f64> = want_points.into_iter().flatten().collect();
                for (name, got, want) in [
                    (points, got_points, want_points),
                    (conf, got_conf, want_conf),
                ] {
                    let scale = want.iter().fold(0f64, |m, v| m.max(v.abs()));
                    let worst = got
                        .iter()
                        .zip(&want)
                        .map(|(g, w)| (g - w).abs())
                        .fold(0f64, f64::max);
                    assert!(
                        worst <= tolerance * scale,
                        "{files:?}, pair ({}, {}), {name}: off by {worst:e}, scale {scale}",
                        prediction.first,
                        prediction.second
                    );
                }
            }
        }
    }
}
