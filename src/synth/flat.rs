//! Flats: several rooms of one storey side by side in one scene, each photographed on its
//! own, with exact ground truth per room.
//!
//! The rooms stand in a row along the flat's x axis, [`WALL_THICKNESS_M`] apart (the
//! partition walls' thickness), each shifted along y by up to 0.6 m so that their long
//! walls are not all in line; they share the storey's height, so their floors and ceilings
//! lie in one plane each. Each room is furnished, decorated (its doors are closed: a photo
//! shows only its own room) and photographed from its own viewpoints. The scene is one
//! Structured3D scene: one `annotation_3d.json` holding every room's planes, lines and
//! junctions (ids unique across the flat, one `semantics` entry per room) and one
//! `2D_rendering/<roomID>` folder per room.

use std::path::Path;

use glam::{DMat3, DVec2, DVec3};
use rand::Rng;
use serde_json::json;

use super::RoomGeometry;
use super::{
    FirstIds, ROOM_TYPES, SceneParts, SynthOptions, SynthScene, build_scene_with_ids,
    checked_intrinsics, dress, footprint, pick, scene_rng, views,
};
use crate::geom::Pose;
use crate::io::structured3d::{Annotation3d, build_flat, write_room};
use crate::model::RoomInput;
use crate::{Error, Result};

/// Thickness of the walls between neighbouring rooms, metres.
pub const WALL_THICKNESS_M: f64 = 0.2;

/// A generated flat: its rooms, each with its own views and truth.
#[derive(Clone, Debug)]
pub struct SynthFlat {
    /// `scene_XXXXX`.
    pub scene_name: String,
    /// The rooms, west to east. Each room's `annotation` holds only its own planes, lines
    /// and junctions (with the flat's ids); [`SynthFlat::annotation`] joins them.
    pub rooms: Vec<SynthScene>,
}

/// Generates flat `index` of `room_count` rooms with seed `seed`; every room takes its
/// view count from `options.views`.
pub fn generate_flat(
    seed: u64,
    index: usize,
    options: &SynthOptions,
    room_count: usize,
) -> Result<SynthFlat> {
    if room_count == 0 {
        return Err(Error::Invalid(
            "synth: a flat needs at least one room".into(),
        ));
    }
    let intrinsics = checked_intrinsics(options)?;
    let (&min_views, &max_views) = (options.views.start(), options.views.end());
    // Not the single rooms' stream: flat `index` is not scene `index` cut into rooms.
    let mut rng = scene_rng(seed ^ 0xF1A7_F1A7_F1A7_F1A7, index);
    let scene_name = format!("scene_{index:05}");
    let height_m = rng.random_range(2.5..3.2);
    let yaw = rng.random_range(0.0..std::f64::consts::TAU);
    let world_from_local = Pose::new(
        DMat3::from_rotation_z(yaw),
        DVec3::new(
            rng.random_range(-3.0..3.0),
            rng.random_range(-3.0..3.0),
            0.0,
        ),
    );
    let mut rooms = Vec::with_capacity(room_count);
    let mut first = FirstIds::default();
    let mut west_x = 0.0;
    let mut room_ids: Vec<i64> = Vec::new();
    for k in 0..room_count {
        let mut built = None;
        for _attempt in 0..25 {
            let shape = pick(&mut rng, &options.shapes);
            let shift = DVec2::new(west_x, rng.random_range(-0.6..0.6));
            let outline: Vec<DVec2> = footprint::footprint(shape, &mut rng)?
                .into_iter()
                .map(|p| p + shift)
                .collect();
            let mut room = RoomGeometry::new(outline, height_m);
            dress(&mut room, options, &mut rng);
            let view_count = rng.random_range(min_views..=max_views);
            if let Some(local_from_cams) =
                views::sample_views(&room, &intrinsics, view_count, &mut rng)
            {
                built = Some((shape, room, local_from_cams));
                break;
            }
        }
        let Some((shape, room, local_from_cams)) = built else {
            return Err(Error::Degenerate(format!(
                "synth: flat {index} (seed {seed}) room {k}: found no room admitting {min_views}..{max_views} overlapping views in 25 attempts"
            )));
        };
        let mut room_id: i64 = rng.random_range(100_000..1_000_000);
        while room_ids.contains(&room_id) {
            room_id += 1;
        }
        room_ids.push(room_id);
        let east_x = room
            .footprint
            .iter()
            .map(|p| p.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let faces = room.face_count() as u32;
        let corners = room.footprint.len() as u32;
        let room_type = pick(&mut rng, &ROOM_TYPES).to_string();
        let image_seed: u64 = rng.random();
        rooms.push(build_scene_with_ids(
            SceneParts {
                scene_name: scene_name.clone(),
                room_id,
                room_type,
                shape,
                geometry: room,
                world_from_local,
                local_from_cams,
                intrinsics,
                image_seed,
            },
            first,
            &std::sync::atomic::AtomicBool::new(false),
        )?);
        first = FirstIds {
            plane: first.plane + faces,
            junction: first.junction + 2 * corners,
            line: first.line + 3 * corners,
        };
        west_x = east_x + WALL_THICKNESS_M;
    }
    Ok(SynthFlat { scene_name, rooms })
}

/// `value` (a 0/1 matrix) as rows; an empty list for anything else.
fn matrix_rows(value: &serde_json::Value) -> Vec<Vec<u8>> {
    serde_json::from_value(value.clone()).unwrap_or_default()
}

/// Block-diagonal join of the rooms' incidence matrices (`rows × columns` each).
fn block_diagonal(blocks: &[(Vec<Vec<u8>>, usize, usize)]) -> Vec<Vec<u8>> {
    let columns: usize = blocks.iter().map(|b| b.2).sum();
    let mut out = Vec::new();
    let mut column = 0;
    for (rows, row_count, column_count) in blocks {
        for r in 0..*row_count {
            let mut row = vec![0u8; columns];
            if let Some(source) = rows.get(r) {
                for (c, &v) in source.iter().take(*column_count).enumerate() {
                    row[column + c] = v;
                }
            }
            out.push(row);
        }
        column += column_count;
    }
    out
}

impl SynthFlat {
    /// The flat's `annotation_3d.json`: every room's junctions, lines, planes and
    /// semantics, with block-diagonal incidence matrices.
    pub fn annotation(&self) -> Annotation3d {
        let mut joined = Annotation3d {
            junctions: Vec::new(),
            lines: Vec::new(),
            planes: Vec::new(),
            semantics: Vec::new(),
            plane_line_matrix: json!([]),
            line_junction_matrix: json!([]),
            cuboids: json!([]),
            manhattan: json!([]),
        };
        let mut plane_line = Vec::new();
        let mut line_junction = Vec::new();
        let mut manhattan = Vec::new();
        for (k, room) in self.rooms.iter().enumerate() {
            let a = &room.annotation;
            plane_line.push((
                matrix_rows(&a.plane_line_matrix),
                a.planes.len(),
                a.lines.len(),
            ));
            line_junction.push((
                matrix_rows(&a.line_junction_matrix),
                a.lines.len(),
                a.junctions.len(),
            ));
            manhattan.push(json!({
                "ID": k,
                "planeID": a.planes.iter().map(|p| p.id).collect::<Vec<u32>>()
            }));
            joined.junctions.extend(a.junctions.iter().cloned());
            joined.lines.extend(a.lines.iter().cloned());
            joined.planes.extend(a.planes.iter().cloned());
            joined.semantics.extend(a.semantics.iter().cloned());
        }
        joined.plane_line_matrix = json!(block_diagonal(&plane_line));
        joined.line_junction_matrix = json!(block_diagonal(&line_junction));
        joined.manhattan = json!(manhattan);
        joined
    }

    /// The flat as the Structured3D reader returns a scene of several rooms: every room's
    /// views, named `ROOMID/VIEW`, with the flat's planes.
    pub fn to_room_input(&self) -> Result<RoomInput> {
        let annotation = self.annotation();
        build_flat(
            &self.scene_name,
            &annotation,
            &Path::new(&self.scene_name).join("annotation_3d.json"),
            self.rooms
                .iter()
                .map(|r| (r.room_id.clone(), r.views.clone()))
                .collect(),
        )
    }

    /// Writes the flat under `root/scene_XXXXX/`.
    pub fn write(&self, root: &Path) -> Result<()> {
        let annotation = self.annotation();
        for room in &self.rooms {
            write_room(
                &root.join(&self.scene_name),
                &annotation,
                &room.room_id,
                &room.views,
            )?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_diagonal_places_each_block_on_the_diagonal() {
        let joined = block_diagonal(&[(vec![vec![1, 0], vec![0, 1]], 2, 2), (vec![vec![1]], 1, 1)]);
        assert_eq!(joined, vec![vec![1, 0, 0], vec![0, 1, 0], vec![0, 0, 1]]);
    }
}
