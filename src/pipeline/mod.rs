//! Runs the stages in order with progress reports and cancellation: a front per source
//! (photos through f2 and f1's backends, a pairs file, the authors' cache) hands its
//! pointmaps to one shared path: f1 detect → align → g1 → the rooms → g2 → assemble.

mod context;
mod edits;
mod files;
mod graph;
mod photos;
mod shared;

use context::RunContext;
pub use edits::{KindEditedRun, edited_run, rerun_with_kinds};
use files::run_on_pairs_with_known_poses;
pub use files::{run_on_pairs, run_on_reference, run_on_reference_with};
pub use graph::{choose_pair_graph, choose_pair_graph_with};
pub use photos::{run_observed, run_with};
pub use shared::median_depth;
use shared::{AlignInput, Cameras, Front, Pointmaps, cameras_for, run_front};

use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, Ordering};

use glam::DVec3;
use rayon::prelude::*;

use crate::align::fuse_with_known_poses;
use crate::align::global::AlignOptions;
use crate::align::sampled::{PairStore, StoredPairs};
use crate::infer::oracle::Oracle;
use crate::infer::{PlaneDetector, PointmapNetwork, PointmapPlanes};
use crate::layout::single_view::{estimate_up, fit_regions, single_view, single_view_with_kinds};
use crate::layout::{Thresholds, assemble::assemble, merge::merge};
use crate::model::{
    AlignedScene, Backend, Clusters, DetectorSource, Edit, GraphChoice, Layout, PairGraph,
    PairPrediction, PoseSource, RegionKind, RegionRef, RoomInput, RunOptions, ViewDetections,
    ViewPlanes,
};
use crate::{Error, Result};

/// A stage of the pipeline, for progress reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stage {
    /// f1: plane regions.
    Detect,
    /// f2: pair pointmaps.
    Pointmaps,
    /// Cameras and fused pointmaps.
    Align,
    /// g1: per-view planes.
    Planes,
    /// g2: wall merge.
    Merge,
    /// The final layout.
    Assemble,
}

impl Stage {
    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Detect => "detect planes",
            Stage::Pointmaps => "pair pointmaps",
            Stage::Align => "align",
            Stage::Planes => "per-view planes",
            Stage::Merge => "merge walls",
            Stage::Assemble => "assemble",
        }
    }
}

/// Every stage's output, kept so each can be shown and an edit re-runs only `assemble`.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// f1 per view.
    pub detections: Vec<ViewDetections>,
    /// f2 per ordered pair kept at full resolution: every pair of the graph, unless they
    /// exceed the pair store's budget ([`PairStore`]: then each photo's most confident led
    /// pairs; [`Self::pair_graph`] lists them all).
    pub pairs: Vec<PairPrediction>,
    /// The pair graph the network ran on; `None` for given pairs (a pairs file, the
    /// authors' cache).
    pub pair_graph: Option<GraphChoice>,
    /// Cameras and fused pointmaps.
    pub scene: AlignedScene,
    /// The solved scale (pair unit → world unit) of each pair in [`Self::pairs`].
    pub pair_scales: Vec<f64>,
    /// Gravity's up (world frame).
    pub up: DVec3,
    /// The thresholds used.
    pub thresholds: Thresholds,
    /// g1 per view.
    pub views: Vec<ViewPlanes>,
    /// g2, over the views of [`Self::room_views`].
    pub clusters: Clusters,
    /// The layout of the room of [`Self::room_views`].
    pub layout: Layout,
    /// The views of the room that `clusters` and `layout` are of, ascending: every view
    /// when the photos show one room, else the first room's ([`crate::layout::rooms`]).
    pub room_views: Vec<usize>,
    /// The capture's other rooms, when its photos show several (a flat), in the order of
    /// their first views; empty for one room.
    pub other_rooms: Vec<RoomPart>,
    /// Why the photos were grouped into those rooms: the links, joins and partitions
    /// ([`crate::layout::rooms::RoomGrouping`]).
    pub room_grouping: crate::layout::rooms::RoomGrouping,
    /// The room's ground truth re-rendered at the network resolution (noise-free; the
    /// oracle's own views), for evaluation without rendering it again.
    pub ground_truth: Option<Vec<crate::infer::oracle::OracleView>>,
}

/// One room of a capture of several: its views, its own wall merge and its layout.
#[derive(Clone, Debug)]
pub struct RoomPart {
    /// Its views, ascending.
    pub views: Vec<usize>,
    /// g2 over those views.
    pub clusters: Clusters,
    /// Its layout.
    pub layout: Layout,
}

impl RunOutput {
    /// Every room of the run: the first (`clusters`, `layout`, as edited by whoever holds
    /// this output) then the others; one entry for one room.
    pub fn rooms(&self) -> Vec<(&[usize], &Clusters, &Layout)> {
        std::iter::once((self.room_views.as_slice(), &self.clusters, &self.layout))
            .chain(
                self.other_rooms
                    .iter()
                    .map(|r| (r.views.as_slice(), &r.clusters, &r.layout)),
            )
            .collect()
    }

    /// Number of rooms the photos show (1 for one room).
    pub fn room_count(&self) -> usize {
        1 + self.other_rooms.len()
    }

    /// This output with room `k` of [`Self::rooms`] first (its clusters and layout in
    /// `clusters`, `layout` and `room_views`, the ones edits apply to) and the first in its
    /// place: the same rooms, with rooms 0 and `k` swapped.
    pub fn with_first_room(&self, k: usize) -> Result<RunOutput> {
        if k == 0 {
            return Ok(self.clone());
        }
        self.swapped_room(k)
    }

    /// As [`Self::with_first_room`] on a shared output: room 0 first is the output itself,
    /// shared (no copy of its pairs and pointmaps).
    pub fn shared_with_first_room(
        self: &std::sync::Arc<Self>,
        k: usize,
    ) -> Result<std::sync::Arc<RunOutput>> {
        if k == 0 {
            return Ok(std::sync::Arc::clone(self));
        }
        self.swapped_room(k).map(std::sync::Arc::new)
    }

    /// A copy with room `k` (≥ 1) and room 0 swapped.
    fn swapped_room(&self, k: usize) -> Result<RunOutput> {
        if k == 0 || k > self.other_rooms.len() {
            return Err(Error::Invalid(format!(
                "there is no room {} (the run has {})",
                k + 1,
                self.room_count()
            )));
        }
        let mut out = self.clone();
        let other = &mut out.other_rooms[k - 1];
        std::mem::swap(&mut out.room_views, &mut other.views);
        std::mem::swap(&mut out.clusters, &mut other.clusters);
        std::mem::swap(&mut out.layout, &mut other.layout);
        Ok(out)
    }
}

fn check_cancel(cancel: &AtomicBool) -> Result<()> {
    if cancel.load(Ordering::Relaxed) {
        Err(Error::Cancelled)
    } else {
        Ok(())
    }
}

/// A stage's output as soon as it is known, for viewers that show stages as they finish.
#[derive(Clone, Debug)]
pub enum Partial {
    /// f1's regions per view.
    Detections(Vec<ViewDetections>),
    /// The cameras and fused pointmaps.
    Scene(Box<AlignedScene>),
    /// g1's planes per view.
    Views(Vec<ViewPlanes>),
    /// g2's clusters.
    Clusters(Box<Clusters>),
}

/// Who hears about a run: `progress(stage, fraction)` as stages advance (from worker
/// threads too), `partial` once per finished stage. Stage outputs are copied for
/// `partial` only when it is there, so runs nobody watches pay nothing for it.
pub struct Observer<'a> {
    /// Progress reports.
    pub progress: &'a (dyn Fn(Stage, f64) + Sync),
    /// Stage outputs.
    pub partial: Option<&'a (dyn Fn(Partial) + Sync)>,
    /// Lines a person should read while the run goes on: the pair graph before the
    /// network runs on it, with the photos that resemble no other.
    pub notice: Option<&'a (dyn Fn(String) + Sync)>,
}

impl Observer<'_> {
    /// Hands `make()` to `partial`, when there is one.
    fn emit(&self, make: impl FnOnce() -> Partial) {
        if let Some(partial) = self.partial {
            partial(make());
        }
    }

    fn tell(&self, line: impl FnOnce() -> String) {
        if let Some(notice) = self.notice {
            notice(line());
        }
    }
}

/// Runs the whole pipeline on `room`. `progress(stage, fraction)` is called as stages
/// advance (from worker threads too); setting `cancel` stops the run with
/// [`Error::Cancelled`] at the next check (between and inside the long stages).
pub fn run(
    room: &RoomInput,
    options: &RunOptions,
    progress: &(dyn Fn(Stage, f64) + Sync),
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    run_observed(
        room,
        options,
        &Observer {
            progress,
            partial: None,
            notice: None,
        },
        cancel,
    )
}

/// Runs the pipeline on an opened input ([`crate::io::input::open_input`]) from where its
/// source starts: photos through f1 and f2, pair predictions through alignment, a
/// reference cache through f3 only.
pub fn run_input(
    room: &RoomInput,
    source: &crate::io::input::InputSource,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput> {
    use crate::io::input::InputSource;
    match source {
        InputSource::Photos => run_observed(room, options, observer, cancel),
        InputSource::Pairs(_) | InputSource::Reference(_) if options.poses == PoseSource::Known => {
            Err(Error::Invalid(
                "known cameras (--poses colmap:DIR) are matched to photos by file name; a pairs \
                 file or a reference cache has no photo files: run on the photos, or use --poses align"
                    .into(),
            ))
        }
        InputSource::Pairs(file) if options.poses == PoseSource::GroundTruth => {
            run_on_pairs_with_known_poses(file, options, observer, cancel)
        }
        InputSource::Pairs(file) => run_on_pairs(
            file.pairs.clone(),
            file.view_count,
            options,
            observer,
            cancel,
        ),
        InputSource::Reference(cache) if options.poses == PoseSource::GroundTruth => {
            Err(Error::Invalid(format!(
                "{}: a reference cache carries its own aligned cameras (dust3r_output.npz poses), \
                 and no ground truth to replace them; --poses gt does not apply, use --poses align",
                cache.dir.display()
            )))
        }
        InputSource::Reference(cache) => run_on_reference(cache, options, observer, cancel),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The run settings' alignment defaults are the alignment's own.
    #[test]
    fn run_options_default_to_the_alignment_defaults() {
        let (run, align) = (RunOptions::default(), AlignOptions::default());
        assert_eq!(run.refine_iterations, align.refine_iterations);
        assert_eq!(run.points_on_rays, align.points_on_rays);
    }
}
