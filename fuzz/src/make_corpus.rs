//! Writes the seed corpora, `fuzz/corpus/<target>/`: the real-format fixtures of
//! `../shared/fixtures` where they are small, and files the library writes itself for a
//! small synthetic room (`make_corpus [OUT] [FIXTURES]`).

use roomlayout_fuzz::targets;

use std::path::{Path, PathBuf};

use npyz::WriterBuilder;
use roomlayout::io;
use roomlayout::model::{Edit, PairPrediction, Pointmap, RegionRef, RunOptions};

type Fallible<T> = Result<T, String>;

fn shown<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

fn put(out: &Path, target: &str, name: &str, bytes: &[u8]) -> Fallible<()> {
    let dir = out.join(target);
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join(name);
    std::fs::write(&path, bytes).map_err(|e| format!("{}: {e}", path.display()))
}

fn copy(out: &Path, target: &str, name: &str, from: &Path) -> Fallible<()> {
    let bytes = std::fs::read(from).map_err(|e| format!("{}: {e}", from.display()))?;
    put(out, target, name, &bytes)
}

fn small_pairs(with_extras: bool) -> Fallible<io::pairs_npz::PairsFile> {
    let (w, h) = (4u32, 3u32);
    let map = |shift: f32| {
        let points = (0..w * h)
            .map(|i| [(i % w) as f32 * 0.1 + shift, (i / w) as f32 * 0.1, 2.0])
            .collect();
        Pointmap::new(w, h, points, vec![5.0; (w * h) as usize]).map_err(shown)
    };
    let pairs = vec![
        PairPrediction {
            first: 0,
            second: 1,
            points_first: map(0.0)?,
            points_second: map(0.3)?,
        },
        PairPrediction {
            first: 1,
            second: 0,
            points_first: map(0.0)?,
            points_second: map(-0.3)?,
        },
    ];
    Ok(io::pairs_npz::PairsFile {
        view_count: 2,
        pairs,
        focal_px: with_extras.then(|| vec![3.0, 3.0]),
        gt_world_from_cam: with_extras.then(|| {
            vec![
                roomlayout::geom::Pose::IDENTITY,
                roomlayout::geom::Pose::IDENTITY,
            ]
        }),
    })
}

fn written(
    scratch: &Path,
    name: &str,
    write: impl FnOnce(&Path) -> Fallible<()>,
) -> Fallible<Vec<u8>> {
    let path = scratch.join(name);
    write(&path)?;
    std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))
}

fn dust3r_output(path: &Path) -> Fallible<()> {
    let (n, h, w) = (2u64, 3u64, 4u64);
    let mut npz = npyz::npz::NpzWriter::create(path).map_err(shown)?;
    let mut points = npz
        .array::<f32>("pts3d", Default::default())
        .map_err(shown)?
        .default_dtype()
        .shape(&[n, h, w, 3])
        .begin_nd()
        .map_err(shown)?;
    points
        .extend((0..n * h * w * 3).map(|i| (i % 7) as f32 * 0.25 + 1.0))
        .map_err(shown)?;
    points.finish().map_err(shown)?;
    let mut poses = npz
        .array::<f32>("poses", Default::default())
        .map_err(shown)?
        .default_dtype()
        .shape(&[n, 4, 4])
        .begin_nd()
        .map_err(shown)?;
    let identity = [
        1.0f32, 0., 0., 0., 0., 1., 0., 0., 0., 0., 1., 0., 0., 0., 0., 1.,
    ];
    poses
        .extend(identity.iter().chain(identity.iter()).copied())
        .map_err(shown)?;
    poses.finish().map_err(shown)?;
    let mut confidence = npz
        .array::<bool>("confidence", Default::default())
        .map_err(shown)?
        .default_dtype()
        .shape(&[n, h, w])
        .begin_nd()
        .map_err(shown)?;
    confidence
        .extend((0..n * h * w).map(|i| i % 3 != 0))
        .map_err(shown)?;
    confidence.finish().map_err(shown)
}

fn main() -> Fallible<()> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "fuzz/corpus".into()));
    let fixtures = PathBuf::from(args.next().unwrap_or_else(|| "../shared/fixtures".into()));
    let scratch = tempfile::tempdir().map_err(shown)?;
    let scratch = scratch.path();

    // Structured3D: the fixture's small files, and the synthetic room's.
    let s3d = fixtures.join("structured3d/scene_40000");
    let views = s3d.join("2D_rendering/4000/perspective/full");
    copy(
        &out,
        "annotation",
        "fixture.json",
        &s3d.join("annotation_3d.json"),
    )?;
    for v in ["0", "1", "2"] {
        copy(
            &out,
            "camera_pose",
            &format!("fixture{v}.txt"),
            &views.join(v).join("camera_pose.txt"),
        )?;
        copy(
            &out,
            "view_layout",
            &format!("fixture{v}.json"),
            &views.join(v).join("layout.json"),
        )?;
    }
    for index in 0..targets::room_file_count()? {
        let (relative, bytes) = targets::room_file(index)?;
        let name = relative.to_string_lossy().replace('/', "_");
        let target_of = match relative.extension().and_then(|e| e.to_str()) {
            Some("txt") => Some("camera_pose"),
            Some("png") => Some("image"),
            Some("json") if name.ends_with("annotation_3d.json") => Some("annotation"),
            Some("json") => Some("view_layout"),
            _ => None,
        };
        if let Some(target) = target_of {
            put(&out, target, &format!("synth_{name}"), &bytes)?;
        }
        let mut picked = vec![index as u8];
        picked.extend_from_slice(&bytes);
        put(&out, "room", &format!("{index:02}_{name}"), &picked)?;
    }

    // Arrays.
    for (name, extras) in [("plain.npz", false), ("with_focal_and_poses.npz", true)] {
        let bytes = written(scratch, name, |p| {
            io::pairs_npz::write_pairs_npz(p, &small_pairs(extras)?).map_err(shown)
        })?;
        put(&out, "pairs_npz", name, &bytes)?;
    }
    put(
        &out,
        "dust3r_output",
        "small.npz",
        &written(scratch, "d.npz", dust3r_output)?,
    )?;
    copy(
        &out,
        "plane_detection",
        "fixture.json",
        &fixtures.join("reference-cache/plane_detection.json"),
    )?;

    // Sessions and an exported layout of the synthetic room.
    let edits = vec![
        Edit::Merge {
            regions: vec![
                RegionRef { view: 0, region: 1 },
                RegionRef { view: 1, region: 2 },
            ],
        },
        Edit::Split {
            region: RegionRef { view: 0, region: 1 },
        },
        Edit::Move {
            region: RegionRef { view: 1, region: 0 },
            to: RegionRef { view: 0, region: 2 },
        },
        Edit::NotWall {
            region: RegionRef { view: 1, region: 3 },
        },
    ];
    let mut session =
        io::session::SessionFile::new(io::session::SessionInput::Demo, RunOptions::default());
    session.edits = edits.clone();
    session.undone = edits[..1].to_vec();
    let bytes = written(scratch, "a.roomlayout.json", |p| {
        io::session::write_session(p, &session).map_err(shown)
    })?;
    put(&out, "session", "demo_with_edits.json", &bytes)?;
    session.input = io::session::SessionInput::Path {
        path: PathBuf::from("/data/scene_00000/2D_rendering/485142"),
    };
    session.edits.clear();
    let bytes = written(scratch, "b.roomlayout.json", |p| {
        io::session::write_session(p, &session).map_err(shown)
    })?;
    put(&out, "session", "path_no_edits.json", &bytes)?;

    let room = targets::small_scene()?.to_room_input().map_err(shown)?;
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let run = roomlayout::pipeline::run(&room, &RunOptions::default(), &|_, _| {}, &cancel)
        .map_err(shown)?;
    let layout =
        io::export::layout_file(&run.layout, &room, &run.scene, &edits, None).map_err(shown)?;
    put(
        &out,
        "layout_file",
        "synth.json",
        &serde_json::to_vec_pretty(&layout).map_err(shown)?,
    )?;

    // models.json.
    put(&out, "models_json", "full.json", br#"{"pointmap_model": "/models/encoder.onnx", "pointmap_decoder": "/models/decoder.onnx", "detector_model": "/models/noncuboid.onnx", "runtime": "native", "execution_provider": "cuda", "batch": 4, "overlap_encoder": true}"#)?;
    put(
        &out,
        "models_json",
        "tract.json",
        br#"{"pointmap_model": "m.onnx", "runtime": "tract"}"#,
    )?;

    // Images: a JPEG beside the synthetic PNGs.
    let mut jpeg = std::io::Cursor::new(Vec::new());
    room.views[0]
        .image
        .write_to(&mut jpeg, image::ImageFormat::Jpeg)
        .map_err(shown)?;
    put(&out, "image", "synth.jpg", jpeg.get_ref())?;

    // ONNX models: the first byte picks the detector (even) or the pair network (odd).
    let models = Path::new("tests/models");
    for (pick, file) in [
        (0u8, "detector.onnx"),
        (1, "pointmap_pair.onnx"),
        (0, "missing_output.onnx"),
        (1, "wrong_dtype.onnx"),
        (1, "wrong_names.onnx"),
        (0, "wrong_rank.onnx"),
    ] {
        let path = models.join(file);
        let mut bytes = vec![pick];
        bytes.extend(std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?);
        put(&out, "onnx_model", file, &bytes)?;
    }
    // COLMAP models, binary and text: one camera, one image, one point seen by it.
    let k = roomlayout::geom::Intrinsics::centred(64, 36, 38.0, 38.0).map_err(shown)?;
    let model = io::colmap::ColmapModel {
        cameras: vec![io::colmap::ColmapCamera::pinhole(1, &k)],
        images: vec![io::colmap::ColmapImage {
            id: 1,
            cam_from_world: roomlayout::geom::Pose::IDENTITY,
            camera_id: 1,
            name: "0.png".into(),
            observations: vec![io::colmap::ColmapObservation {
                pixel: glam::DVec2::new(10.0, 5.0),
                point_id: Some(1),
            }],
        }],
        points: vec![io::colmap::ColmapPoint {
            id: 1,
            position: glam::DVec3::new(0.1, 0.2, 2.0),
            rgb: [200, 100, 50],
            error: 0.5,
            track: vec![(1, 0)],
        }],
    };
    for (encoding, target) in [
        (io::colmap::ColmapEncoding::Binary, "colmap_binary"),
        (io::colmap::ColmapEncoding::Text, "colmap_text"),
    ] {
        let files = io::colmap::encode_model(&model, encoding).map_err(shown)?;
        put(&out, target, "small_model", &targets::colmap_input(&files))?;
    }
    // A RealEstate10K camera file of two frames.
    put(
        &out,
        "realestate10k",
        "two_frames.txt",
        b"https://www.youtube.com/watch?v=abc\n\
          1000 0.6 1.07 0.5 0.5 0 0 1 0 0 0 0 1 0 0 0 0 1 0\n\
          2000 0.6 1.07 0.5 0.5 0 0 1 0 0 0.1 0 1 0 0 0 0 1 0\n",
    )?;
    println!("seed corpora written to {}", out.display());
    Ok(())
}
