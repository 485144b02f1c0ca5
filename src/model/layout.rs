use glam::{DVec2, DVec3};
use serde::{Deserialize, Serialize};

use super::{PlaneKind, Scale};
use crate::geom::{Plane, Pose};

/// A region of one view: `(view index, region id)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RegionRef {
    /// View index.
    pub view: usize,
    /// Region id within the view's detections.
    pub region: usize,
}

/// A plane fitted to one region (g1), world frame, normal towards the view's camera.
#[derive(Clone, Debug, PartialEq)]
pub struct FittedPlane {
    /// The region.
    pub region: RegionRef,
    /// Its class.
    pub kind: PlaneKind,
    /// The fitted plane (world frame).
    pub plane: Plane,
    /// Inlier count.
    pub inliers: usize,
    /// Its weight where planes are fused and walls merged: the inlier count, times
    /// [`OUTSIDE_BOXES_WEIGHT`](crate::layout::single_view::OUTSIDE_BOXES_WEIGHT) for a
    /// region found outside the detector's boxes.
    pub weight: f64,
    /// Mean of the inliers (world frame).
    pub centroid: DVec3,
    /// RMS distance of the inliers, world units.
    pub rms: f64,
    /// Whether the region is a plane of the pointmap that no detector box took
    /// ([`PlaneRegion::outside_boxes`](crate::model::PlaneRegion)).
    pub outside_boxes: bool,
}

/// A wall region of one view reduced to a segment (g1).
#[derive(Clone, Debug, PartialEq)]
pub struct WallSegment {
    /// The fitted wall plane.
    pub fit: FittedPlane,
    /// The segment's two ends (world frame, on the plane, at the inliers' mean height).
    pub ends: [DVec3; 2],
    /// Lowest and highest inlier height along `up` (world units, `up · p`).
    pub height_range: (f64, f64),
    /// Walls of the same view this one meets, with the corner point (world frame).
    pub adjacent: Vec<(usize, DVec3)>,
}

/// A region g1 could not use, and why.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RejectedRegion {
    /// The region.
    pub region: RegionRef,
    /// Why g1 left it out, in words for the user.
    pub reason: String,
}

/// Everything g1 found in one view.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewPlanes {
    /// View index.
    pub view: usize,
    /// Camera centre (world frame).
    pub camera_centre: DVec3,
    /// The view's camera (world frame), for what it can see.
    pub world_from_cam: crate::geom::Pose,
    /// Its intrinsics (pixels of its pointmap).
    pub intrinsics: crate::geom::Intrinsics,
    /// Floor regions.
    pub floors: Vec<FittedPlane>,
    /// Ceiling regions.
    pub ceilings: Vec<FittedPlane>,
    /// Wall regions as segments.
    pub walls: Vec<WallSegment>,
    /// Regions that could not be used.
    pub rejected: Vec<RejectedRegion>,
}

/// A wall's orientation class in the layout frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Orientation {
    /// Along the layout x axis (a Manhattan wall).
    AlongX,
    /// Along the layout z axis (a Manhattan wall).
    AlongZ,
    /// Neither: its own direction class (index into [`Clusters::oblique_directions`]).
    Oblique(usize),
}

/// One wall segment through the steps of g2, in layout x-z coordinates (metres or the
/// run's unit): projected on the floor, rotated to the Manhattan frame, snapped to its
/// orientation class, clustered.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentSteps {
    /// The segment's region.
    pub region: RegionRef,
    /// Index of the segment in its view's `walls`.
    pub wall: usize,
    /// Ends projected on the floor plane, before the Manhattan rotation.
    pub projected: [DVec2; 2],
    /// Ends after the Manhattan rotation (layout x-z).
    pub rotated: [DVec2; 2],
    /// Orientation class.
    pub orientation: Orientation,
    /// Unit direction of the class (layout x-z).
    pub direction: DVec2,
    /// Signed position of the snapped line along the class normal `(-d.y, d.x)`.
    pub position: f64,
    /// Extent along `direction`, `lo ≤ hi`.
    pub extent: (f64, f64),
    /// Snapped ends (layout x-z).
    pub snapped: [DVec2; 2],
    /// Wall cluster the segment belongs to.
    pub cluster: usize,
}

impl SegmentSteps {
    /// Length of the snapped segment.
    pub fn length(&self) -> f64 {
        self.extent.1 - self.extent.0
    }
}

/// How wall segments were clustered.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MergeMethod {
    /// The paper's Algorithm 1 (greedy, by position).
    Greedy,
    /// Partition by recursive minimum cut of the compatibility graph.
    Global,
}

/// g2's output: floor and ceiling fused over views, and every wall segment assigned to a
/// wall cluster (one per physical wall). Edits change `segments[..].cluster`.
#[derive(Clone, Debug, PartialEq)]
pub struct Clusters {
    /// Layout frame (y up, walls axis-aligned) to world.
    pub world_from_layout: Pose,
    /// Manhattan rotation about y from the projected to the rotated frame, radians.
    pub manhattan_angle_rad: f64,
    /// Fused floor (world frame), if any view saw one.
    pub floor: Option<Plane>,
    /// Regions fused into the floor.
    pub floor_members: Vec<RegionRef>,
    /// Fused ceiling (world frame), if any view saw one.
    pub ceiling: Option<Plane>,
    /// Regions fused into the ceiling.
    pub ceiling_members: Vec<RegionRef>,
    /// Directions (layout x-z, unit) of the oblique orientation classes.
    pub oblique_directions: Vec<DVec2>,
    /// Every wall segment with its steps and cluster.
    pub segments: Vec<SegmentSteps>,
    /// How the clusters were made.
    pub method: MergeMethod,
    /// Wall clusters the merge left out because most of the photos that look at their
    /// place do not see them (their segments are not in `segments`).
    pub unseen: Vec<UnseenWall>,
}

/// A wall cluster left out of the merge: fewer than
/// [`crate::layout::merge::UNSEEN_FRACTION`] of the photos that look at its place, with
/// no wall of better support in between, saw it; or it is seen by fewer than that
/// fraction of the best-seen wall's photos, and those see its place through a wall.
#[derive(Clone, Debug, PartialEq)]
pub struct UnseenWall {
    /// Its segments' regions.
    pub regions: Vec<RegionRef>,
    /// Photos with a segment in it.
    pub seen_by: usize,
    /// Photos whose image holds some of its segments' midpoints unoccluded, those
    /// included.
    pub looked_at_by: usize,
    /// Every photo that saw it sees its place through a wall of better support.
    pub behind_walls: bool,
}

impl Clusters {
    /// Renumbers the clusters so that each takes the id of the `reference` cluster it
    /// shares the most segment regions with (the pairs sharing most are matched first,
    /// each id used once); a cluster matching none takes an id past every id of both.
    /// A re-run of g2 after an edit keeps its clusters' ids, and so their colours.
    pub fn renumber_like(&mut self, reference: &Clusters) {
        use std::collections::{BTreeMap, BTreeSet};
        let old_of: BTreeMap<RegionRef, usize> = reference
            .segments
            .iter()
            .map(|s| (s.region, s.cluster))
            .collect();
        let mut shared: BTreeMap<(usize, usize), usize> = BTreeMap::new();
        for s in &self.segments {
            if let Some(&old) = old_of.get(&s.region) {
                *shared.entry((s.cluster, old)).or_default() += 1;
            }
        }
        let mut pairs: Vec<((usize, usize), usize)> = shared.into_iter().collect();
        pairs.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let mut id_of: BTreeMap<usize, usize> = BTreeMap::new();
        let mut taken = BTreeSet::new();
        for ((new, old), _) in pairs {
            if !id_of.contains_key(&new) && taken.insert(old) {
                id_of.insert(new, old);
            }
        }
        let mut next = reference
            .segments
            .iter()
            .chain(&self.segments)
            .map(|s| s.cluster + 1)
            .max()
            .unwrap_or(0);
        for id in self.cluster_ids() {
            id_of.entry(id).or_insert_with(|| {
                next += 1;
                next - 1
            });
        }
        for s in &mut self.segments {
            if let Some(&id) = id_of.get(&s.cluster) {
                s.cluster = id;
            }
        }
    }

    /// Cluster ids in use, sorted.
    pub fn cluster_ids(&self) -> Vec<usize> {
        let mut ids: Vec<usize> = self.segments.iter().map(|s| s.cluster).collect();
        ids.sort_unstable();
        ids.dedup();
        ids
    }
}

/// A wall's geometry in the layout frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WallGeometry {
    /// Unit direction along the wall (layout x-z).
    pub direction: DVec2,
    /// Position along the normal `(-direction.y, direction.x)`.
    pub position: f64,
    /// Extent along `direction`.
    pub extent: (f64, f64),
    /// Height range (layout y) of the wall: floor to ceiling.
    pub height: (f64, f64),
    /// The wall cluster it came from (for a wall drawn by hand, a number past every
    /// cluster's).
    pub cluster: usize,
    /// The id of a wall drawn by hand ([`crate::model::Edit::AddWall`]); `None` for a
    /// detected wall.
    #[serde(default)]
    pub drawn: Option<usize>,
}

/// One plane of the final layout (P).
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutPlane {
    /// Index in `Layout::planes`.
    pub id: usize,
    /// Wall, floor or ceiling.
    pub kind: PlaneKind,
    /// The plane, world frame, normal into the room.
    pub plane: Plane,
    /// Boundary polygon, world frame.
    pub polygon: Vec<DVec3>,
    /// The view regions merged into it.
    pub members: Vec<RegionRef>,
    /// For walls: the rectangle in the layout frame.
    pub wall: Option<WallGeometry>,
}

/// A 3D line where two planes meet (L).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LayoutLine {
    /// The two planes (indices into `Layout::planes`).
    pub planes: [usize; 2],
    /// The segment's ends (world frame).
    pub endpoints: [DVec3; 2],
}

/// A junction: an end of one or more lines (J).
#[derive(Clone, Debug, PartialEq)]
pub struct LayoutJunction {
    /// Position, world frame.
    pub point: DVec3,
    /// Planes meeting there.
    pub planes: Vec<usize>,
    /// Lines ending there.
    pub lines: Vec<usize>,
}

/// The assembled room layout {P, L, J, W}.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// Metric or arbitrary scale (of the run).
    pub scale: Scale,
    /// Metres per layout unit: 1 for a metric run, the factor a known length gave
    /// ([`crate::model::Edit::SetKnownLength`]), `None` when lengths have no unit.
    pub metres_per_unit: Option<f64>,
    /// Layout frame (y up, walls axis-aligned) to world.
    pub world_from_layout: Pose,
    /// Floor height in the layout frame, if there is a floor.
    pub floor_y: Option<f64>,
    /// Ceiling height in the layout frame, if there is a ceiling.
    pub ceiling_y: Option<f64>,
    /// Planes: floor, ceiling, then walls in their order around the room.
    pub planes: Vec<LayoutPlane>,
    /// Lines where two planes meet (world frame).
    pub lines: Vec<LayoutLine>,
    /// Points where three planes meet (world frame).
    pub junctions: Vec<LayoutJunction>,
    /// `plane_adjacency[a][b]` = 1 when planes a and b share a line.
    pub plane_adjacency: Vec<Vec<u8>>,
    /// `line_adjacency[a][b]` = 1 when lines a and b share a junction.
    pub line_adjacency: Vec<Vec<u8>>,
    /// Wall plane indices in order around the room.
    pub wall_order: Vec<usize>,
    /// Doors, windows and plain openings in its walls.
    pub openings: Vec<super::LayoutOpening>,
}

impl Layout {
    /// The index in `planes` of the wall `wall` names: a detected wall by a member
    /// region, a drawn one by its id; `None` when it is not in the layout.
    pub fn find_wall(&self, wall: super::WallRef) -> Option<usize> {
        self.planes.iter().position(|p| match (wall, p.wall) {
            (super::WallRef::Region(region), Some(g)) => {
                g.drawn.is_none() && p.members.contains(&region)
            }
            (super::WallRef::Drawn(id), Some(g)) => g.drawn == Some(id),
            (_, None) => false,
        })
    }

    /// Number of planes of each kind: (walls, floors, ceilings).
    pub fn counts(&self) -> (usize, usize, usize) {
        let count = |k| self.planes.iter().filter(|p| p.kind == k).count();
        (
            count(PlaneKind::Wall),
            count(PlaneKind::Floor),
            count(PlaneKind::Ceiling),
        )
    }
}

impl WallGeometry {
    /// The wall's two ends in the layout x-z plane (run units): end 0 at `extent.0`.
    pub fn ends(&self) -> [DVec2; 2] {
        let n = DVec2::new(-self.direction.y, self.direction.x);
        [
            self.direction * self.extent.0 + n * self.position,
            self.direction * self.extent.1 + n * self.position,
        ]
    }

    /// Length along its direction (run units).
    pub fn length(&self) -> f64 {
        self.extent.1 - self.extent.0
    }
}

/// Hand-made layouts for unit tests.
#[cfg(test)]
pub(crate) mod test_rooms {
    use super::*;
    use glam::DMat3;

    /// A layout (identity `world_from_layout`, floor at 0, ceiling at 2.5) whose walls run
    /// between the given ends (layout x-z), in that order around the room.
    pub fn walls_layout(walls: &[[DVec2; 2]], metres_per_unit: Option<f64>) -> Layout {
        let planes: Vec<LayoutPlane> = walls
            .iter()
            .enumerate()
            .map(|(i, [a, b])| {
                let direction = (*b - *a).normalize();
                let normal = DVec2::new(-direction.y, direction.x);
                let plane = Plane {
                    normal: DVec3::new(normal.x, 0.0, normal.y),
                    offset: -normal.dot(*a),
                };
                LayoutPlane {
                    id: i,
                    kind: PlaneKind::Wall,
                    plane,
                    polygon: Vec::new(),
                    members: vec![RegionRef { view: 0, region: i }],
                    wall: Some(WallGeometry {
                        direction,
                        position: normal.dot(*a),
                        extent: (direction.dot(*a), direction.dot(*b)),
                        height: (0.0, 2.5),
                        cluster: i,
                        drawn: None,
                    }),
                }
            })
            .collect();
        Layout {
            scale: Scale::Arbitrary,
            metres_per_unit,
            world_from_layout: Pose::new(DMat3::IDENTITY, DVec3::ZERO),
            floor_y: Some(0.0),
            ceiling_y: Some(2.5),
            wall_order: (0..planes.len()).collect(),
            openings: Vec::new(),
            planes,
            lines: Vec::new(),
            junctions: Vec::new(),
            plane_adjacency: Vec::new(),
            line_adjacency: Vec::new(),
        }
    }

    /// The walls of an L-shaped room, 4 × 4 with the 2 × 2 quadrant at large x and large
    /// z cut out: its notch corner (the reflex one) is (2, 2). Area 12, perimeter 16.
    pub fn l_walls() -> Vec<[DVec2; 2]> {
        let corners = [
            (0.0, 0.0),
            (4.0, 0.0),
            (4.0, 2.0),
            (2.0, 2.0),
            (2.0, 4.0),
            (0.0, 4.0),
        ]
        .map(|(x, z)| DVec2::new(x, z));
        (0..6).map(|i| [corners[i], corners[(i + 1) % 6]]).collect()
    }
}
