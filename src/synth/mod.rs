//! Procedural rooms with exact ground truth, written in the Structured3D format.
//!
//! A room is a rectilinear footprint ([`Shape`]: rectangle, L, U, T, Z, cross, stair)
//! extruded to a height of 2.4–3.4 m, rotated by a random yaw and shifted, furnished with
//! boxes standing against the walls (and sometimes a table), decorated with doors, windows
//! and pictures, lit by ceiling lamps, and photographed from 2–5 eye-height viewpoints
//! that each see several planes and overlap each other. Everything is drawn from one
//! seeded generator: the same `(seed, index)` gives the same scene, byte for byte.

mod annotation;
mod flat;
mod footprint;
mod furnish;
mod layout2d;
mod scene;
mod shade;
mod views;

use std::ops::RangeInclusive;
use std::path::{Path, PathBuf};

use glam::{DMat3, DVec2, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use annotation::annotation;
pub use flat::{SynthFlat, generate_flat};
pub use footprint::Shape;
pub use scene::RoomGeometry;

use crate::geom::{Intrinsics, Pose};
use crate::io::structured3d::{Annotation3d, CameraPose, ViewFiles, build_room, write_room};
use crate::model::{DepthMap, RoomInput};
use crate::{Error, Result};
use furnish::{decorate, furnish, light};

/// What to generate.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthOptions {
    /// Number of views per room, drawn uniformly from this range (at least 1).
    pub views: RangeInclusive<usize>,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Focal length in pixels (fx = fy).
    pub focal_px: f64,
    /// Whether rooms are furnished.
    pub furniture: bool,
    /// Footprints drawn from (uniformly).
    pub shapes: Vec<Shape>,
}

impl Default for SynthOptions {
    fn default() -> Self {
        SynthOptions {
            views: 2..=5,
            width: 1280,
            height: 720,
            focal_px: 762.0,
            furniture: true,
            shapes: Shape::ALL.to_vec(),
        }
    }
}

/// The generator's own truth for one view, from ray casting (independent of the
/// `layout.json` masks that describe the same thing).
#[derive(Clone, Debug)]
pub struct SynthViewTruth {
    /// Occlusion-free layout z-depth (furniture ignored), metres.
    pub layout_depth: DepthMap,
    /// The room plane id of the nearest layout face per pixel, row-major.
    pub layout_plane_id: Vec<u32>,
}

/// One generated scene (one room), in the Structured3D file model.
#[derive(Clone, Debug)]
pub struct SynthScene {
    /// `scene_XXXXX`.
    pub scene_name: String,
    /// The room id (folder name under `2D_rendering`).
    pub room_id: String,
    /// The footprint family.
    pub shape: Shape,
    /// The room in its footprint frame.
    pub geometry: RoomGeometry,
    /// Footprint frame to world (yaw about z and a shift), metres.
    pub world_from_local: Pose,
    /// `annotation_3d.json`.
    pub annotation: Annotation3d,
    /// The view folders' files.
    pub views: Vec<ViewFiles>,
    /// Per view, the ray-cast truth.
    pub truth: Vec<SynthViewTruth>,
}

fn scene_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng_seed = [0u8; 32];
    rng_seed[..8].copy_from_slice(&seed.to_le_bytes());
    rng_seed[8..16].copy_from_slice(&(index as u64).to_le_bytes());
    rng_seed[16..24].copy_from_slice(b"roomsynt");
    ChaCha8Rng::from_seed(rng_seed)
}

const WALL_PAINTS: [[f64; 3]; 8] = [
    [0.78, 0.74, 0.66],
    [0.62, 0.7, 0.74],
    [0.72, 0.66, 0.58],
    [0.8, 0.8, 0.78],
    [0.6, 0.68, 0.56],
    [0.76, 0.62, 0.55],
    [0.68, 0.68, 0.76],
    [0.82, 0.77, 0.6],
];

const ROOM_TYPES: [&str; 6] = [
    "living room",
    "bedroom",
    "kitchen",
    "study",
    "dining room",
    "office",
];

pub(super) fn pick<T: Copy>(rng: &mut impl Rng, items: &[T]) -> T {
    items[rng.random_range(0..items.len())]
}

/// The first plane, junction and line id of a room's annotation: 0 for a scene of one
/// room; past the previous rooms' ids in a flat, whose rooms share one annotation.
#[derive(Clone, Copy, Debug, Default)]
struct FirstIds {
    plane: u32,
    junction: u32,
    line: u32,
}

/// Generates scene `index` of the dataset with seed `seed`.
pub fn generate_scene(seed: u64, index: usize, options: &SynthOptions) -> Result<SynthScene> {
    generate_scene_cancellable(
        seed,
        index,
        options,
        &std::sync::atomic::AtomicBool::new(false),
    )
}

/// [`generate_scene`], stopping with [`Error::Cancelled`] between views once `cancel` is
/// set.
pub fn generate_scene_cancellable(
    seed: u64,
    index: usize,
    options: &SynthOptions,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<SynthScene> {
    let intrinsics = checked_intrinsics(options)?;
    let (&min_views, &max_views) = (options.views.start(), options.views.end());
    let mut rng = scene_rng(seed, index);
    let scene_name = format!("scene_{index:05}");
    for _attempt in 0..25 {
        let shape = pick(&mut rng, &options.shapes);
        let height_m = rng.random_range(2.4..3.4);
        let mut room = RoomGeometry::new(footprint::footprint(shape, &mut rng)?, height_m);
        dress(&mut room, options, &mut rng);
        let view_count = rng.random_range(min_views..=max_views);
        let Some(local_from_cams) = views::sample_views(&room, &intrinsics, view_count, &mut rng)
        else {
            continue;
        };
        let yaw = rng.random_range(0.0..std::f64::consts::TAU);
        let world_from_local = Pose::new(
            DMat3::from_rotation_z(yaw),
            DVec3::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                0.0,
            ),
        );
        let room_id: i64 = rng.random_range(100_000..1_000_000);
        let room_type = pick(&mut rng, &ROOM_TYPES);
        let image_seed: u64 = rng.random();
        return build_scene_cancellable(
            SceneParts {
                scene_name,
                room_id,
                room_type: room_type.to_string(),
                shape,
                geometry: room,
                world_from_local,
                local_from_cams,
                intrinsics,
                image_seed,
            },
            cancel,
        );
    }
    Err(Error::Degenerate(format!(
        "synth: scene {index} (seed {seed}): found no room admitting {min_views}..{max_views} overlapping views in 25 attempts"
    )))
}

/// Paints a room, furnishes it (unless `options` says not to), decorates and lights it.
fn dress(room: &mut RoomGeometry, options: &SynthOptions, rng: &mut impl Rng) {
    room.wall_colour = DVec3::from_array(pick(rng, &WALL_PAINTS)) * 0.7;
    room.floor_colour = DVec3::new(0.42, 0.26, 0.13) * rng.random_range(0.7..1.3);
    if options.furniture {
        furnish(room, rng);
    }
    decorate(room, rng);
    light(room, rng);
}

/// The photos' intrinsics of `options`, after checking the options can make a scene.
fn checked_intrinsics(options: &SynthOptions) -> Result<Intrinsics> {
    let (&min_views, &max_views) = (options.views.start(), options.views.end());
    if min_views == 0 || max_views < min_views {
        return Err(Error::Invalid(format!(
            "synth: views must be a range MIN..MAX with 1 ≤ MIN ≤ MAX, got {min_views}..{max_views}"
        )));
    }
    if options.shapes.is_empty() {
        return Err(Error::Invalid(
            "synth: no footprint shapes to draw from".into(),
        ));
    }
    let intrinsics = Intrinsics::centred(
        options.width,
        options.height,
        options.focal_px,
        options.focal_px,
    )?;
    if intrinsics.width < 64 || intrinsics.height < 36 {
        return Err(Error::Invalid(format!(
            "synth: images must be at least 64×36 pixels, got {}×{}",
            intrinsics.width, intrinsics.height
        )));
    }
    Ok(intrinsics)
}

/// Everything a scene is made from; [`build_scene`] renders it. Lets tests build rooms
/// of any footprint (rectilinear or not) seen from chosen cameras.
#[derive(Clone, Debug)]
pub struct SceneParts {
    /// `scene_XXXXX`.
    pub scene_name: String,
    /// Room id.
    pub room_id: i64,
    /// Room type written in the annotation.
    pub room_type: String,
    /// The footprint family (informational for hand-built rooms).
    pub shape: Shape,
    /// The room in its footprint frame (any counter-clockwise simple footprint).
    pub geometry: RoomGeometry,
    /// Footprint frame to world.
    pub world_from_local: Pose,
    /// Cameras (OpenCV axes) in the footprint frame.
    pub local_from_cams: Vec<Pose>,
    /// Photo intrinsics.
    pub intrinsics: Intrinsics,
    /// Seed of the textures.
    pub image_seed: u64,
}

/// The camera at `eye` looking at `target` (footprint frame, z up), rolled by `roll_rad`:
/// a `local_from_cam` with OpenCV axes.
pub fn camera_looking_at(eye: DVec3, target: DVec3, roll_rad: f64) -> Pose {
    Pose::new(views::look_rotation(target - eye, roll_rad), eye)
}

/// Renders a scene from its parts: annotation, every view's files, and the ray-cast truth.
pub fn build_scene(parts: SceneParts) -> Result<SynthScene> {
    build_scene_cancellable(parts, &std::sync::atomic::AtomicBool::new(false))
}

/// [`build_scene`], stopping with [`Error::Cancelled`] between views once `cancel` is set.
pub fn build_scene_cancellable(
    parts: SceneParts,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<SynthScene> {
    build_scene_with_ids(parts, FirstIds::default(), cancel)
}

/// [`build_scene_cancellable`] with the annotation's ids starting at `first`.
fn build_scene_with_ids(
    parts: SceneParts,
    first: FirstIds,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<SynthScene> {
    let SceneParts {
        scene_name,
        room_id,
        room_type,
        shape,
        geometry: room,
        world_from_local,
        local_from_cams,
        intrinsics,
        image_seed,
    } = parts;
    let intrinsics = &intrinsics;
    let room_type = room_type.as_str();
    for (i, cam) in local_from_cams.iter().enumerate() {
        let eye = cam.translation;
        if !footprint::contains(&room.footprint, DVec2::new(eye.x, eye.y))
            || eye.z <= 0.0
            || eye.z >= room.height_m
        {
            return Err(Error::Invalid(format!(
                "synth: camera {i} at {eye:?} is not inside the room"
            )));
        }
    }
    let (annotation, corners_local) =
        annotation(&room, &world_from_local, room_id, room_type, first);
    let plane_ids: Vec<u32> = annotation.planes.iter().map(|p| p.id).collect();
    let room_id_text = room_id.to_string();
    let mut views = Vec::with_capacity(local_from_cams.len());
    let mut truth = Vec::with_capacity(local_from_cams.len());
    for (i, local_from_cam) in local_from_cams.iter().enumerate() {
        if cancel.load(std::sync::atomic::Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        let rendered =
            shade::render_view(&room, local_from_cam, intrinsics, image_seed ^ i as u64)?;
        let cam_from_local = local_from_cam.inverse();
        let regions = layout2d::face_regions(&room, &cam_from_local, intrinsics);
        let corners_cam: Vec<(i64, DVec3)> = corners_local
            .iter()
            .map(|(id, p)| (*id, cam_from_local.transform_point(*p)))
            .collect();
        let layout = layout2d::layout_json(&room, &regions, &plane_ids, &corners_cam, intrinsics);
        let world_from_cam = world_from_local.compose(local_from_cam);
        let name = i.to_string();
        views.push(ViewFiles {
            dir: PathBuf::from(&scene_name)
                .join("2D_rendering")
                .join(&room_id_text)
                .join("perspective/full")
                .join(&name),
            name,
            camera_pose: CameraPose::from_world_from_cam(&world_from_cam, intrinsics),
            layout,
            rgb: rendered.rgb,
            rgb_name: "rgb_rawlight.png".into(),
            depth_mm: rendered.depth_mm,
        });
        truth.push(SynthViewTruth {
            layout_depth: DepthMap::new(
                intrinsics.width,
                intrinsics.height,
                rendered.layout_depth_m,
            )?,
            layout_plane_id: rendered
                .layout_face
                .iter()
                .map(|&f| plane_ids.get(f as usize).copied().unwrap_or(u32::MAX))
                .collect(),
        });
    }
    Ok(SynthScene {
        scene_name,
        room_id: room_id_text,
        shape,
        geometry: room,
        world_from_local,
        annotation,
        views,
        truth,
    })
}

impl SynthScene {
    /// The scene as the Structured3D reader would return it after writing, built in
    /// memory from the same file contents.
    pub fn to_room_input(&self) -> Result<RoomInput> {
        build_room(
            &format!("{}/{}", self.scene_name, self.room_id),
            &self.annotation,
            &PathBuf::from(&self.scene_name).join("annotation_3d.json"),
            &self.room_id,
            self.views.clone(),
        )
    }

    /// Writes the scene under `root/scene_XXXXX/`.
    pub fn write(&self, root: &Path) -> Result<()> {
        write_room(
            &root.join(&self.scene_name),
            &self.annotation,
            &self.room_id,
            &self.views,
        )
    }
}

/// The built-in demo room: an L-shaped furnished room photographed from three views,
/// generated in memory (no files needed).
pub fn demo_room() -> Result<RoomInput> {
    demo_room_cancellable(&std::sync::atomic::AtomicBool::new(false))
}

/// [`demo_room`], stopping with [`Error::Cancelled`] between views once `cancel` is set.
pub fn demo_room_cancellable(cancel: &std::sync::atomic::AtomicBool) -> Result<RoomInput> {
    let options = SynthOptions {
        views: 3..=3,
        shapes: vec![Shape::L],
        ..SynthOptions::default()
    };
    let scene = generate_scene_cancellable(2025, 0, &options, cancel)?;
    // Reading the scene back (masks and plane depth rasterised per view) is a good part of
    // the time: a cancel during the generation's last view stops here.
    if cancel.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(Error::Cancelled);
    }
    let mut room = scene.to_room_input()?;
    room.name = "demo (synthetic L-shaped room)".into();
    Ok(room)
}

/// Parses a view-count range: `N` or `MIN..MAX` (inclusive).
pub fn parse_view_range(text: &str) -> std::result::Result<RangeInclusive<usize>, String> {
    let parse = |s: &str| {
        s.trim()
            .parse::<usize>()
            .map_err(|_| format!("`{s}` is not a whole number"))
    };
    let range = match text.split_once("..") {
        Some((a, b)) => parse(a)?..=parse(b.trim_start_matches('='))?,
        None => {
            let n = parse(text)?;
            n..=n
        }
    };
    if *range.start() == 0 || range.end() < range.start() {
        return Err(format!("`{text}`: expected MIN..MAX with 1 ≤ MIN ≤ MAX"));
    }
    Ok(range)
}
