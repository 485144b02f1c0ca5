//! Files other tools read and write, checked by those tools: COLMAP models read and written
//! by PyPI `pycolmap` (COLMAP's own reader and writer), and nerfstudio's `transforms.json`
//! read back, on the Structured3D fixture room; the floor plans' doors and windows read by
//! `ezdxf` and `svgelements`.
//!
//! Needs python3 with pycolmap, ezdxf and svgelements (`.ci/run` installs them); without
//! them the tests fail and say so.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test helpers may fail loudly

use std::path::Path;
use std::process::Command;

use roomlayout::geom::Pose;

mod common;

fn roomlayout(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_roomlayout"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs a Python script with `args`, returning its stdout; panics with its stderr.
fn python(script: &str, args: &[&str]) -> String {
    let out = Command::new("python3")
        .arg("-c")
        .arg(script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("python3 could not start: {e}"));
    assert!(
        out.status.success(),
        "python3 failed (these tests need pycolmap: pip install pycolmap; .ci/run installs it):\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// pycolmap writes a model of the given cameras (JSON: name, width, height, fx, fy, cx, cy,
/// cam_from_world as a row-major 3×4), binary into argv[2] and text into argv[3].
const PYCOLMAP_WRITE: &str = r#"
import json, sys
import numpy as np
import pycolmap
cameras = json.load(open(sys.argv[1]))
r = pycolmap.Reconstruction()
for i, c in enumerate(cameras, start=1):
    cam = pycolmap.Camera(model="PINHOLE", width=c["width"], height=c["height"],
                          params=[c["fx"], c["fy"], c["cx"], c["cy"]], camera_id=i)
    r.add_camera_with_trivial_rig(cam)
    m = np.array(c["cam_from_world"])
    pose = pycolmap.Rigid3d(pycolmap.Rotation3d(m[:, :3]), m[:, 3])
    r.add_image_with_trivial_frame(pycolmap.Image(name=c["name"], camera_id=i, image_id=i), pose)
r.write_binary(sys.argv[2])
r.write_text(sys.argv[3])
"#;

/// pycolmap reads the model in argv[1] and prints its images (name, camera parameters,
/// cam_from_world 3×4), its point count and its mean reprojection error as JSON.
const PYCOLMAP_READ: &str = r#"
import json, sys
import pycolmap
r = pycolmap.Reconstruction(sys.argv[1])
r.update_point_3d_errors()  # its own reprojection errors, not the ones written
images = []
for image_id in sorted(r.images):
    image = r.images[image_id]
    camera = r.cameras[image.camera_id]
    images.append({"name": image.name, "model": camera.model.name,
                   "size": [camera.width, camera.height],
                   "params": list(camera.params),
                   "cam_from_world": image.cam_from_world().matrix().tolist(),
                   "observations": image.num_points3D})
print(json.dumps({"images": images, "points": r.num_points3D(),
                  "error": r.compute_mean_reprojection_error()}))
"#;

fn rows_3x4(pose: &Pose) -> Vec<Vec<f64>> {
    pose.to_rows()[..3].iter().map(|r| r.to_vec()).collect()
}

fn assert_poses_close(a: &Pose, b: &Pose, tolerance: f64, what: &str) {
    let (a, b) = (a.to_rows(), b.to_rows());
    for (ra, rb) in a.iter().zip(&b) {
        for (x, y) in ra.iter().zip(rb) {
            assert!((x - y).abs() < tolerance, "{what}: {a:?} vs {b:?}");
        }
    }
}

/// Runs `run ROOM --noise 0 --poses POSES --out OUT` on the fixture room, checks that it
/// prints `said` and recovers every plane, and that `layout.json`'s cameras are the room's
/// true ones to 1e-6; returns the layout.
fn run_with_true_cameras(
    poses: &str,
    out: &Path,
    said: &str,
) -> roomlayout::io::export::LayoutFile {
    let room_dir = common::fixture_room();
    let room = roomlayout::io::input::open_input(&room_dir).unwrap().room;
    let run = roomlayout(&[
        "run",
        room_dir.to_str().unwrap(),
        "--noise",
        "0",
        "--poses",
        poses,
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&run.stdout).into_owned();
    assert!(
        run.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(stdout.contains(said), "{stdout}");
    assert!(
        stdout.contains("plane precision 1.000, recall 1.000"),
        "{stdout}"
    );
    let layout = roomlayout::io::export::read_layout_file(&out.join("layout.json")).unwrap();
    for (record, view) in layout.cameras.iter().zip(&room.views) {
        let truth = view.ground_truth.as_ref().unwrap().world_from_cam;
        assert_poses_close(&record.world_from_cam, &truth, 1e-6, poses);
    }
    layout
}

#[test]
fn colmap_models_written_by_pycolmap_give_the_cameras_and_ours_read_back_in_pycolmap() {
    let dir = tempfile::tempdir().unwrap();
    let room_dir = common::fixture_room();
    let room = roomlayout::io::input::open_input(&room_dir).unwrap().room;
    // The fixture's true cameras, written by pycolmap under the photos' view names.
    let cameras: Vec<serde_json::Value> = room
        .views
        .iter()
        .map(|v| {
            let k = v.intrinsics.unwrap();
            let world_from_cam = v.ground_truth.as_ref().unwrap().world_from_cam;
            serde_json::json!({
                "name": format!("{}.png", v.name), "width": k.width, "height": k.height,
                "fx": k.fx, "fy": k.fy, "cx": k.cx, "cy": k.cy,
                "cam_from_world": rows_3x4(&world_from_cam.inverse()),
            })
        })
        .collect();
    let json = dir.path().join("cameras.json");
    std::fs::write(&json, serde_json::to_string(&cameras).unwrap()).unwrap();
    let (binary, text) = (dir.path().join("sparse_bin"), dir.path().join("sparse_txt"));
    std::fs::create_dir_all(&binary).unwrap();
    std::fs::create_dir_all(&text).unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_owned();
    python(PYCOLMAP_WRITE, &[&s(&json), &s(&binary), &s(&text)]);

    // Both encodings read as the same cameras, the true ones to 1e-6.
    let from_binary = roomlayout::io::colmap::read_model(&binary).unwrap();
    let from_text = roomlayout::io::colmap::read_model(&text).unwrap();
    assert_eq!(from_binary.images.len(), room.views.len());
    for (view, (b, t)) in room
        .views
        .iter()
        .zip(from_binary.images.iter().zip(&from_text.images))
    {
        let truth = view.ground_truth.as_ref().unwrap().world_from_cam.inverse();
        assert_poses_close(&b.cam_from_world, &truth, 1e-6, "binary");
        assert_poses_close(&t.cam_from_world, &truth, 1e-6, "text");
        assert_eq!(b.name, format!("{}.png", view.name));
    }
    assert_eq!(from_binary.cameras, from_text.cameras);

    // `run --poses colmap:DIR` takes those cameras: the layout's cameras are COLMAP's, and
    // with exact pointmaps every plane comes back.
    for model in [&binary, &text] {
        let out = dir.path().join("out");
        let layout = run_with_true_cameras(
            &format!("colmap:{}", s(model)),
            &out,
            "cameras: 3 of the 3 images of the COLMAP model",
        );
        for (record, view) in layout.cameras.iter().zip(&room.views) {
            let k = view.intrinsics.unwrap();
            assert!(
                (record.intrinsics.fx - k.fx).abs() < 1e-6,
                "{:?}",
                record.intrinsics
            );
        }

        // pycolmap reads the exported model: the same cameras as layout.json to 1e-6, the
        // fused points, each seen where it was measured.
        let read: serde_json::Value =
            serde_json::from_str(&python(PYCOLMAP_READ, &[&s(&out.join("colmap"))])).unwrap();
        let images = read["images"].as_array().unwrap();
        assert_eq!(images.len(), layout.cameras.len());
        for (image, record) in images.iter().zip(&layout.cameras) {
            assert_eq!(image["name"], format!("{}.png", record.name));
            assert_eq!(image["model"], "PINHOLE");
            let params: Vec<f64> = serde_json::from_value(image["params"].clone()).unwrap();
            let k = &record.intrinsics;
            for (p, q) in params.iter().zip([k.fx, k.fy, k.cx, k.cy]) {
                assert!((p - q).abs() < 1e-6, "{params:?} vs {k:?}");
            }
            let m: Vec<Vec<f64>> = serde_json::from_value(image["cam_from_world"].clone()).unwrap();
            let mut rows = [[0.0, 0.0, 0.0, 1.0]; 4];
            for (r, row) in m.iter().enumerate() {
                rows[r].copy_from_slice(row);
            }
            let cam_from_world = Pose::from_rows(&rows).unwrap();
            assert_poses_close(
                &cam_from_world.inverse(),
                &record.world_from_cam,
                1e-6,
                "export",
            );
            assert!(image["observations"].as_u64().unwrap() > 10_000, "{image}");
        }
        let points = read["points"].as_u64().unwrap();
        assert!(points > 30_000 && points <= 200_000, "{points}");
        // The fused points lie on their pixels' rays to a fraction of a pixel.
        assert!(read["error"].as_f64().unwrap() < 0.5, "{read}");

        // nerfstudio's transforms.json beside it: OpenGL axes (the y and z columns of
        // world_from_cam negated), the photos' own files, the same intrinsics.
        let transforms =
            roomlayout::io::nerfstudio::read_transforms(&out.join("transforms.json")).unwrap();
        assert_eq!(transforms.camera_model, "OPENCV");
        assert_eq!(transforms.ply_file_path, "cloud.ply");
        for (frame, record) in transforms.frames.iter().zip(&layout.cameras) {
            let pose = roomlayout::io::nerfstudio::world_from_cam(&frame.transform_matrix).unwrap();
            assert_poses_close(&pose, &record.world_from_cam, 1e-12, "transforms.json");
            let forward = record.world_from_cam.rotation.z_axis;
            let seen = roomlayout::io::nerfstudio::viewing_direction(frame);
            assert!(seen.distance(forward) < 1e-12, "{seen} vs {forward}");
            assert_eq!(
                frame.transform_matrix[0][1],
                -record.world_from_cam.to_rows()[0][1]
            );
            assert!(Path::new(&frame.file_path).is_file(), "{}", frame.file_path);
            assert!(
                frame
                    .file_path
                    .ends_with(&format!("{}/rgb_rawlight.png", record.name))
            );
            assert_eq!(
                (frame.fl_x, frame.w, frame.h),
                (record.intrinsics.fx, 1280, 720)
            );
        }
    }

    // A model missing one of the photos is refused naming it.
    let mut partial = from_binary.clone();
    partial.images.retain(|i| i.name != "1.png");
    let partial_dir = dir.path().join("partial");
    roomlayout::io::colmap::write_model(
        &partial_dir,
        &partial,
        roomlayout::io::colmap::ColmapEncoding::Binary,
    )
    .unwrap();
    let run = roomlayout(&[
        "run",
        &s(&room_dir),
        "--poses",
        &format!("colmap:{}", s(&partial_dir)),
        "--out",
        &s(&dir.path().join("refused")),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(stderr.contains("no image for photo `1`"), "{stderr}");
    // Commands other than run say where the option belongs.
    let eval = roomlayout(&[
        "eval",
        &s(&room_dir),
        "--poses",
        &format!("colmap:{}", s(&binary)),
    ]);
    assert!(String::from_utf8_lossy(&eval.stderr).contains("read by `roomlayout run`"));
}

/// Runs the Khronos glTF validator (npm `gltf-validator`, installed by `.ci/run` into
/// `target/gltf-validator`, or where `ROOMLAYOUT_GLTF_VALIDATOR` names its package) on
/// `files`, returning each file's (errors, warnings, the error and warning messages).
fn validate_gltf(files: &[&Path]) -> Vec<(u64, u64, String)> {
    let package = std::env::var_os("ROOMLAYOUT_GLTF_VALIDATOR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("target/gltf-validator/node_modules/gltf-validator")
        });
    assert!(
        package.is_dir(),
        "{}: the glTF validator is not installed (npm install --prefix target/gltf-validator gltf-validator@2.0.0-dev.3.10; .ci/run does it)",
        package.display()
    );
    let script = r#"
const fs = require('fs');
const validator = require(process.argv[1]);
(async () => {
  for (const file of process.argv.slice(2)) {
    const report = await validator.validateBytes(new Uint8Array(fs.readFileSync(file)));
    const shown = report.issues.messages.filter(m => m.severity <= 1).map(m => m.code + ' ' + m.pointer + ': ' + m.message);
    console.log(JSON.stringify([report.issues.numErrors, report.issues.numWarnings, shown.join('; ')]));
  }
})();
"#;
    let out = Command::new("node")
        .arg("-e")
        .arg(script)
        .arg(&package)
        .args(files)
        .output()
        .unwrap_or_else(|e| panic!("node could not start: {e}"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

/// `layout.glb` with its cameras and, with `--glb-points`, the fused points, and a layout
/// with nothing in it, pass the Khronos validator with no error and no warning; the OBJ's
/// faces are triangles whose area is the polygons' (an L-shaped floor is not convex).
#[test]
fn layout_glb_passes_the_khronos_validator_and_obj_faces_are_triangles() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let run = roomlayout(&[
        "run",
        "--noise",
        "0",
        "--glb-points",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let empty = dir.path().join("empty.glb");
    let nothing = roomlayout::model::Layout {
        scale: roomlayout::model::Scale::Arbitrary,
        metres_per_unit: None,
        world_from_layout: Pose::IDENTITY,
        floor_y: None,
        ceiling_y: None,
        planes: Vec::new(),
        lines: Vec::new(),
        junctions: Vec::new(),
        plane_adjacency: Vec::new(),
        line_adjacency: Vec::new(),
        wall_order: Vec::new(),
        openings: Vec::new(),
    };
    std::fs::write(&empty, roomlayout::io::gltf::layout_glb(&nothing).unwrap()).unwrap();
    let glb = out.join("layout.glb");
    for (errors, warnings, messages) in validate_gltf(&[&glb, &empty]) {
        assert_eq!((errors, warnings), (0, 0), "{messages}");
    }
    // The cameras and the points are in it.
    let bytes = std::fs::read(&glb).unwrap();
    let json_length = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let document: serde_json::Value = serde_json::from_slice(&bytes[20..20 + json_length]).unwrap();
    assert_eq!(document["cameras"].as_array().unwrap().len(), 3);
    let points = document["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["name"] == "fused points")
        .unwrap();
    assert_eq!(points["primitives"][0]["mode"], 0);

    // OBJ: every face a triangle, their area the polygons'.
    let obj = std::fs::read_to_string(out.join("layout.obj")).unwrap();
    let layout = roomlayout::io::export::read_layout_file(&out.join("layout.json")).unwrap();
    let vertices: Vec<glam::DVec3> = obj
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let c: Vec<f64> = l.split(' ').map(|x| x.parse().unwrap()).collect();
            glam::DVec3::new(c[0], c[1], c[2])
        })
        .collect();
    let mut area = 0.0;
    for face in obj.lines().filter_map(|l| l.strip_prefix("f ")) {
        let corners: Vec<usize> = face
            .split(' ')
            .map(|i| i.parse::<usize>().unwrap() - 1)
            .collect();
        assert_eq!(corners.len(), 3, "{face}");
        let [a, b, c] = [0, 1, 2].map(|k| vertices[corners[k]]);
        area += (b - a).cross(c - a).length() / 2.0;
    }
    let polygon_area: f64 = layout
        .planes
        .iter()
        .map(|p| {
            let n = glam::DVec3::from_array(p.normal);
            let v: Vec<glam::DVec3> = p
                .polygon
                .iter()
                .map(|q| glam::DVec3::from_array(*q))
                .collect();
            (0..v.len())
                .map(|i| v[i].cross(v[(i + 1) % v.len()]))
                .sum::<glam::DVec3>()
                .dot(n)
                .abs()
                / 2.0
        })
        .sum();
    assert!(
        (area - polygon_area).abs() < 1e-6 * polygon_area,
        "{area} vs {polygon_area}"
    );
}

/// A RealEstate10K camera file (written here by hand from the fixture's true cameras, as the
/// dataset lays it out: normalised intrinsics, 3×4 cam_from_world, frames named by their
/// timestamp) gives `run` its cameras: they come back in `layout.json`, and every plane
/// with exact pointmaps. `--frames N` picks N photos of a folder evenly.
#[test]
fn realestate10k_cameras_are_known_poses_and_frames_are_picked_evenly() {
    let dir = tempfile::tempdir().unwrap();
    let room_dir = common::fixture_room();
    let room = roomlayout::io::input::open_input(&room_dir).unwrap().room;
    let mut text = String::from("https://www.youtube.com/watch?v=fixture\n");
    for view in &room.views {
        let k = view.intrinsics.unwrap();
        let cam_from_world = view.ground_truth.as_ref().unwrap().world_from_cam.inverse();
        let rows = cam_from_world.to_rows();
        let pose: Vec<String> = rows[..3]
            .iter()
            .flatten()
            .map(|v| format!("{v:.17}"))
            .collect();
        text.push_str(&format!(
            "{} {} {} {} {} 0.0 0.0 {}\n",
            view.name,
            k.fx / k.width as f64,
            k.fy / k.height as f64,
            k.cx / k.width as f64,
            k.cy / k.height as f64,
            pose.join(" ")
        ));
    }
    let cameras = dir.path().join("clip.txt");
    std::fs::write(&cameras, text).unwrap();
    run_with_true_cameras(
        &format!("realestate10k:{}", cameras.display()),
        &dir.path().join("out"),
        "cameras: 3 of the 3 frames",
    );

    // --frames: 3 of 7 frames, the first, the middle and the last.
    let clip = dir.path().join("frames");
    std::fs::create_dir_all(&clip).unwrap();
    for t in 0..7 {
        image::RgbImage::from_pixel(32, 24, image::Rgb([t * 30, 40, 50]))
            .save(clip.join(format!("{}.png", 1_000_000 + t as u64 * 33_000)))
            .unwrap();
    }
    let picked = roomlayout(&[
        "run",
        clip.to_str().unwrap(),
        "--frames",
        "3",
        "--out",
        dir.path().join("f").to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&picked.stdout);
    assert!(stdout.contains("frames: 3 of the 7 photos"), "{stdout}");
    // The oracle cannot run on photos alone; the frames were read (the error is the run's).
    let stderr = String::from_utf8_lossy(&picked.stderr);
    assert!(!stderr.contains("--frames"), "{stderr}");
    // A HEIC frame that is not one (the last in name order, so picked): refused by name,
    // as unreadable where libheif decodes it, else with how to convert it.
    std::fs::write(clip.join("IMG_0001.HEIC"), b"not decoded").unwrap();
    let heic = roomlayout(&["run", clip.to_str().unwrap(), "--frames", "3"]);
    let stderr = String::from_utf8_lossy(&heic.stderr);
    assert!(!heic.status.success());
    assert!(
        stderr.contains("IMG_0001.HEIC")
            && (stderr.contains("not a readable HEIC photo") || stderr.contains("heif-convert")),
        "{stderr}"
    );
}

/// `tools/dust3r_to_pairs.py` turns DUSt3R's `inference()` output (the fixture's pair
/// predictions laid out as that dict: view1/view2 idx, pred1 pts3d, pred2
/// pts3d_in_other_view, confidences; pickled with numpy arrays, as the tool reads without
/// torch) into a pairs.npz that `align` reads to the same cameras as the fixture itself.
#[test]
fn dust3r_inference_output_converts_to_the_same_pairs() {
    let dir = tempfile::tempdir().unwrap();
    let fixture = common::fixtures().join("pairs/two_views.npz");
    let pickled = dir.path().join("output.pkl");
    python(
        r#"
import pickle, sys
import numpy as np
d = np.load(sys.argv[1])
output = {"view1": {"idx": list(d["view1_idx"]), "img": None, "instance": ["a", "b"]},
          "view2": {"idx": list(d["view2_idx"]), "img": None},
          "pred1": {"pts3d": d["pred1_pts3d"], "conf": d["pred1_conf"]},
          "pred2": {"pts3d_in_other_view": d["pred2_pts3d"], "conf": d["pred2_conf"]},
          "loss": None}
pickle.dump(output, open(sys.argv[2], "wb"))
"#,
        &[fixture.to_str().unwrap(), pickled.to_str().unwrap()],
    );
    let converted = dir.path().join("pairs.npz");
    let tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/dust3r_to_pairs.py");
    let run_tool = Command::new("python3")
        .arg(&tool)
        .args([
            pickled.to_str().unwrap(),
            converted.to_str().unwrap(),
            "--focal",
            "304.8",
        ])
        .output()
        .unwrap();
    assert!(
        run_tool.status.success(),
        "{}",
        String::from_utf8_lossy(&run_tool.stderr)
    );
    let said = String::from_utf8_lossy(&run_tool.stdout);
    assert!(
        said.contains("2 pairs of 2 photos, 512x288 pointmaps"),
        "{said}"
    );
    let cameras = |path: &Path| -> Vec<String> {
        let out = roomlayout(&["align", path.to_str().unwrap()]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.trim_start().starts_with("view "))
            .map(String::from)
            .collect()
    };
    let (ours, theirs) = (cameras(&converted), cameras(&fixture));
    assert_eq!(ours.len(), 2);
    assert_eq!(ours, theirs);
    // Not inference()'s output: the tool says what it expected.
    let wrong = dir.path().join("wrong.pkl");
    python(
        "import pickle, sys; pickle.dump({'view1': {}}, open(sys.argv[1], 'wb'))",
        &[wrong.to_str().unwrap()],
    );
    let out = Command::new("python3")
        .arg(&tool)
        .args([wrong.to_str().unwrap(), converted.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing view2"));
}

/// The output of mini-dust3r's `inference()` for DUSt3R's architecture with small random
/// weights, saved with `torch.save` (`tests/dust3r/`, written by
/// `tools/make_dust3r_fixture.py`): the tool reads it without torch to exactly the arrays
/// torch reads (`expected_pairs.npz`), `align` takes the result, and a torch file whose
/// pickle would build anything but tensors and plain data is refused without running it.
#[test]
fn a_real_dust3r_torch_file_converts_without_torch() {
    let dir = tempfile::tempdir().unwrap();
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/dust3r");
    let tool = Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/dust3r_to_pairs.py");
    let converted = dir.path().join("pairs.npz");
    let convert = |input: &Path| {
        Command::new("python3")
            .arg(&tool)
            .args([input.to_str().unwrap(), converted.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let said = common::stdout_of_success(&convert(&fixtures.join("inference_output.pth")));
    assert!(
        said.contains("6 pairs of 3 photos, 64x48 pointmaps"),
        "{said}"
    );
    let same = python(
        r#"
import sys
import numpy as np
ours, torchs = np.load(sys.argv[1]), np.load(sys.argv[2])
assert sorted(ours.files) == sorted(torchs.files), (ours.files, torchs.files)
for key in torchs.files:
    assert ours[key].dtype == torchs[key].dtype and np.array_equal(ours[key], torchs[key]), key
print("same", len(torchs.files))
"#,
        &[
            converted.to_str().unwrap(),
            fixtures.join("expected_pairs.npz").to_str().unwrap(),
        ],
    );
    assert_eq!(same.trim(), "same 6");
    let aligned = common::stdout_of_success(&roomlayout(&["align", converted.to_str().unwrap()]));
    assert!(aligned.contains("3 views, 6 pairs"), "{aligned}");

    // A torch zip whose pickle calls os.system: refused, and the command never runs.
    let evil = dir.path().join("evil.pth");
    let marker = dir.path().join("ran");
    python(
        r#"
import os, pickle, sys, zipfile
class Run:
    def __reduce__(self):
        return (os.system, ("touch " + sys.argv[2],))
with zipfile.ZipFile(sys.argv[1], "w") as z:
    z.writestr("out/data.pkl", pickle.dumps({"view1": Run()}, protocol=2))
    z.writestr("out/byteorder", "little")
"#,
        &[evil.to_str().unwrap(), marker.to_str().unwrap()],
    );
    let out = convert(&evil);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("system: not a tensor or plain data"),
        "{stderr}"
    );
    assert!(!marker.exists(), "the file's command ran");
}

/// ezdxf and svgelements read the door and the window of an edited demo layout's floor
/// plans: on the DXF layers `doors` (the leaf, a LINE, and its swing, a quarter ARC as
/// wide as the door) and `windows` (two LINEs as wide as the window), and in the SVG as
/// the groups `door-1` (a leaf line and an arc path) and `window-2` (two lines).
#[test]
fn floor_plans_doors_and_windows_read_by_ezdxf_and_svgelements() {
    use roomlayout::model::{Edit, Opening, OpeningKind, WallRef};
    let room = roomlayout::synth::demo_room().unwrap();
    let out = common::demo_run();
    // The longest wall, long enough for both.
    let length =
        |p: &&roomlayout::model::LayoutPlane| p.wall.map_or(0.0, |g| g.extent.1 - g.extent.0);
    let wall = out
        .layout
        .planes
        .iter()
        .filter(|p| p.wall.is_some())
        .max_by(|a, b| length(a).total_cmp(&length(b)))
        .map(|p| WallRef::Region(p.members[0]))
        .unwrap();
    let opening = |id, kind, along, sill| Edit::AddOpening {
        opening: Opening {
            id,
            wall,
            kind,
            along,
            sill,
            head: 2.0,
            swing: None,
        },
    };
    let edits = vec![
        opening(1, OpeningKind::Door, [0.3, 1.2], 0.0),
        opening(2, OpeningKind::Window, [1.6, 2.8], 0.9),
    ];
    let (_, layout) = roomlayout::edit::edited_layout(
        &out.views,
        &out.clusters,
        out.scene.scale,
        &out.thresholds,
        &edits,
    )
    .unwrap();
    let factor = layout.metres_per_unit.unwrap_or(1.0);
    let dir = tempfile::tempdir().unwrap();
    roomlayout::io::export::write_layout(dir.path(), &layout, &room, &out.scene, &edits, None)
        .unwrap();
    let read = python(
        r#"
import json, sys
import ezdxf, svgelements
doc = ezdxf.readfile(sys.argv[1])
entities = [(e.dxf.layer, e.dxftype(), e) for e in doc.modelspace()]
def length(e):
    return ((e.dxf.end.x - e.dxf.start.x) ** 2 + (e.dxf.end.y - e.dxf.start.y) ** 2) ** 0.5
out = {
    "door_lines": [length(e) for l, t, e in entities if l == "doors" and t == "LINE"],
    "door_arcs": [[e.dxf.radius, (e.dxf.end_angle - e.dxf.start_angle) % 360]
                  for l, t, e in entities if l == "doors" and t == "ARC"],
    "window_lines": [length(e) for l, t, e in entities if l == "windows" and t == "LINE"],
}
svg = svgelements.SVG.parse(sys.argv[2])
groups = {g.id: g for g in svg.elements() if isinstance(g, svgelements.Group) and g.id}
def kinds(group):
    return sorted(type(e).__name__ for e in group.select() if e is not group
                  and not isinstance(e, svgelements.Group))
out["svg_door"] = kinds(groups["door-1"]) if "door-1" in groups else None
out["svg_window"] = kinds(groups["window-2"]) if "window-2" in groups else None
print(json.dumps(out))
"#,
        &[
            dir.path().join("floorplan.dxf").to_str().unwrap(),
            dir.path().join("floorplan.svg").to_str().unwrap(),
        ],
    );
    let read: serde_json::Value = serde_json::from_str(&read).unwrap();
    let numbers = |key: &str| -> Vec<f64> {
        read[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    let door = numbers("door_lines");
    assert_eq!(door.len(), 1, "{read}");
    assert!((door[0] - 0.9 * factor).abs() < 1e-6, "{read}");
    let arcs = read["door_arcs"].as_array().unwrap();
    assert_eq!(arcs.len(), 1, "{read}");
    assert!(
        (arcs[0][0].as_f64().unwrap() - 0.9 * factor).abs() < 1e-6,
        "{read}"
    );
    assert!((arcs[0][1].as_f64().unwrap() - 90.0).abs() < 1e-6, "{read}");
    let window = numbers("window_lines");
    assert_eq!(window.len(), 2, "{read}");
    assert!(
        window.iter().all(|l| (l - 1.2 * factor).abs() < 1e-6),
        "{read}"
    );
    assert_eq!(
        read["svg_door"],
        serde_json::json!(["Path", "SimpleLine"]),
        "{read}"
    );
    assert_eq!(
        read["svg_window"],
        serde_json::json!(["SimpleLine", "SimpleLine"]),
        "{read}"
    );
}
