//! The application's state and everything it can do, kept apart from the UI code: the
//! loaded input, the run's outputs, the edit history, the selection, sessions and export.
//! Every method is plain Rust over owned data, so tests can drive it without a window.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::background::drop_off_ui_thread;
use crate::edit::History;
use crate::io::input::InputSource;
use crate::io::session::{RoomEdits, SessionFile, SessionInput, write_session};
use crate::model::AlignedScene;
use crate::model::RunOptions;
use crate::model::{
    Clusters, Edit, Layout, PlaneKind, RegionKind, RegionRef, RoomInput, ViewDetections,
    ViewPlanes, WallGeometry, WallRef,
};
use crate::pipeline::{Partial, Rekinded, RunOutput, edited_run};

/// An opened input, ready to run.
#[derive(Clone)]
pub struct Loaded {
    /// What it was opened from.
    pub input: SessionInput,
    /// The photos (placeholders for a `pairs.npz`) and any ground truth.
    pub room: Arc<RoomInput>,
    /// What the run starts from (photos, pair predictions or a reference cache).
    pub source: Arc<InputSource>,
}

/// A finished run with the edits applied.
pub struct Reconstruction {
    /// Every stage's output, as the pipeline left it.
    pub output: Arc<RunOutput>,
    /// g2's clusters after the applied edits.
    pub clusters: Clusters,
    /// The layout assembled from `clusters`.
    pub layout: Layout,
    /// g1 and g2 again with the kinds of the applied kind edits, while there are any.
    pub rekinded: Option<Rekinded>,
}

impl Reconstruction {
    /// g1's views the edits apply to: the run's, or those with the edited kinds.
    pub fn views(&self) -> &[ViewPlanes] {
        match &self.rekinded {
            Some(r) => &r.views,
            None => &self.output.views,
        }
    }
}

/// Stage outputs of the run in flight, shown as they arrive.
#[derive(Default)]
pub struct PartialOutputs {
    /// f1.
    pub detections: Option<Arc<Vec<ViewDetections>>>,
    /// Cameras and fused pointmaps.
    pub scene: Option<Arc<AlignedScene>>,
    /// g1.
    pub views: Option<Arc<Vec<ViewPlanes>>>,
    /// g2 (before edits).
    pub clusters: Option<Arc<Clusters>>,
}

/// What is selected: wall clusters (highlighted in every panel) and one segment (the
/// target of split, move and not-a-wall).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Selection {
    /// Selected cluster numbers.
    pub clusters: BTreeSet<usize>,
    /// The selected segment.
    pub segment: Option<RegionRef>,
    /// The selected wall of the layout (the bird's-eye's edit tool): the target of the
    /// wall handles, Delete and a known length.
    pub wall: Option<WallRef>,
}

/// The whole state.
pub struct AppState {
    /// Run settings.
    pub options: RunOptions,
    /// The input.
    pub loaded: Option<Loaded>,
    /// The run in flight's outputs so far.
    pub partial: PartialOutputs,
    /// The last finished run.
    pub result: Option<Reconstruction>,
    /// The edit list.
    pub history: History,
    /// The selection.
    pub selection: Selection,
    /// Where the session is saved (autosaved after every edit).
    pub session_path: PathBuf,
    /// Where exports go.
    pub export_dir: PathBuf,
    /// Bumped whenever data shown changes (vertex data is re-uploaded).
    pub data_generation: u64,
    /// Bumped whenever colours change (edits, selection).
    pub style_generation: u64,
    /// Bumped whenever another room is shown (an input or session opened, another room of
    /// a flat picked): the panels fit their views to it once its layout is there.
    pub room_generation: u64,
    /// The status bar's message when it is an error (until dismissed or replaced by a
    /// later message); set it with [`Self::report_error`].
    pub error: Option<String>,
    /// The status bar's message when it is not an error; set with [`Self::report_status`].
    pub status: Option<String>,
    /// Whether `status` is a warning (an edit that lost something: [`Self::report_warning`]).
    pub status_warns: bool,
    /// Every message shown, oldest first, at most [`MESSAGE_LOG_LEN`].
    log: std::collections::VecDeque<LoggedMessage>,
    /// The last finished run as the pipeline gave it; `result` holds it with the room
    /// being edited first ([`Self::select_room`]).
    base_output: Option<Arc<RunOutput>>,
    /// The room being inspected and edited, for a capture of several rooms (index into
    /// the run's rooms; `history` is its edit list).
    pub active_room: usize,
    /// The edit lists of the capture's other rooms, by room.
    parked: BTreeMap<usize, History>,
    /// A finished run that would drop edits, held (the current run and its edits stay)
    /// until the user takes it ([`Self::take_pending_run`]) or not
    /// ([`Self::keep_current_run`]).
    pub pending_run: Option<PendingRun>,
    /// The run and edits a taken run replaced, for [`Self::restore_previous_run`].
    previous_run: Option<PreviousRun>,
}

/// A finished run whose replay keeps only some of the edits.
#[derive(Clone)]
pub struct PendingRun {
    base: Arc<RunOutput>,
    /// The edits that still apply to it, in order.
    pub kept: Vec<Edit>,
    /// The edits that do not, each with why.
    pub dropped: Vec<(Edit, String)>,
}

/// What a taken run replaced: its run and every room's edits.
#[derive(Clone)]
struct PreviousRun {
    base: Option<Arc<RunOutput>>,
    active_room: usize,
    history: History,
    parked: BTreeMap<usize, History>,
}

/// How many messages the log keeps.
pub const MESSAGE_LOG_LEN: usize = 100;

/// One message of the status bar's log.
#[derive(Clone, Debug, PartialEq)]
pub struct LoggedMessage {
    /// An error (else a status line).
    pub error: bool,
    /// A warning: a status line saying what an edit lost.
    pub warning: bool,
    /// The text as shown.
    pub text: String,
    /// When it was shown, as the wall clock's `HH:MM:SS` (UTC).
    pub at: String,
}

impl AppState {
    /// Shows `text` as an error in the status bar, in place of any earlier message (which
    /// stays in the log).
    pub fn report_error(&mut self, text: impl Into<String>) {
        let text = text.into();
        self.log_message(true, false, &text);
        self.status = None;
        self.status_warns = false;
        self.error = Some(text);
    }

    /// Shows `text` as the status bar's message, in place of any earlier one (an error
    /// too: it stays in the log).
    pub fn report_status(&mut self, text: impl Into<String>) {
        let text = text.into();
        self.log_message(false, false, &text);
        self.error = None;
        self.status = Some(text);
        self.status_warns = false;
    }

    /// As [`Self::report_status`], shown as a warning (what an edit removed or opened).
    pub fn report_warning(&mut self, text: impl Into<String>) {
        self.report_status(text);
        self.status_warns = true;
        if let Some(last) = self.log.back_mut() {
            last.warning = true;
        }
    }

    /// The messages shown so far, oldest first.
    pub fn message_log(&self) -> impl DoubleEndedIterator<Item = &LoggedMessage> {
        self.log.iter()
    }

    fn log_message(&mut self, error: bool, warning: bool, text: &str) {
        let seconds = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .unwrap_or(0);
        let at = format!(
            "{:02}:{:02}:{:02}",
            seconds / 3600 % 24,
            seconds / 60 % 60,
            seconds % 60
        );
        if self.log.len() == MESSAGE_LOG_LEN {
            self.log.pop_front();
        }
        self.log.push_back(LoggedMessage {
            error,
            warning,
            text: text.to_string(),
            at,
        });
    }

    /// An empty state saving sessions to `session_path` and exporting to `export_dir`.
    pub fn new(session_path: PathBuf, export_dir: PathBuf) -> Self {
        AppState {
            options: RunOptions::default(),
            loaded: None,
            partial: PartialOutputs::default(),
            result: None,
            history: History::default(),
            selection: Selection::default(),
            session_path,
            export_dir,
            data_generation: 1,
            style_generation: 1,
            error: None,
            status: None,
            status_warns: false,
            room_generation: 0,
            log: Default::default(),
            base_output: None,
            active_room: 0,
            parked: BTreeMap::new(),
            pending_run: None,
            previous_run: None,
        }
    }

    /// Takes a newly opened input (the previous room, run and edits are replaced);
    /// `session` carries the settings and edits of a reopened session.
    pub fn set_loaded(&mut self, loaded: Loaded, session: Option<SessionFile>) {
        drop_off_ui_thread((
            self.loaded.replace(loaded),
            self.result.take(),
            std::mem::take(&mut self.partial),
            self.base_output.take(),
            self.pending_run.take(),
            self.previous_run.take(),
        ));
        self.selection = Selection::default();
        self.parked.clear();
        self.active_room = 0;
        self.history = match session {
            Some(s) => {
                self.options = s.options;
                self.active_room = s.room;
                for other in s.other_rooms {
                    self.parked
                        .insert(other.room, History::new(other.edits, other.undone));
                }
                History::new(s.edits, s.undone)
            }
            None => History::default(),
        };
        self.error = None;
        self.room_generation += 1;
        self.bump_data();
    }

    /// Stores a stage output of the run in flight.
    pub fn take_partial(&mut self, partial: Partial) {
        match partial {
            Partial::Detections(d) => self.partial.detections = Some(Arc::new(d)),
            Partial::Scene(s) => self.partial.scene = Some(Arc::new(*s)),
            Partial::Views(v) => self.partial.views = Some(Arc::new(v)),
            Partial::Clusters(c) => self.partial.clusters = Some(Arc::new(*c)),
        }
        self.bump_data();
    }

    /// Takes a finished run and replays the history's edits on it. When some edits no
    /// longer apply (the run changed), nothing is replaced yet: the run is held as
    /// [`Self::pending_run`], with the edits it keeps and those it drops, for the user to
    /// take or not.
    pub fn set_output(&mut self, output: RunOutput) {
        let base = Arc::new(output);
        let room = if self.active_room < base.room_count() {
            self.active_room
        } else {
            0
        };
        let installed = base.shared_with_first_room(room);
        let dropped_rooms = self.active_room >= base.room_count();
        let edits = self.history.applied().to_vec();
        let dropped = match (&installed, dropped_rooms) {
            (_, true) => edits
                .iter()
                .map(|e| {
                    let why = format!(
                        "the session's room {} is not in this run ({} room(s))",
                        self.active_room + 1,
                        base.room_count()
                    );
                    (e.clone(), why)
                })
                .collect(),
            (Ok(o), false) => replay_keeping(o, &edits).1,
            (Err(_), false) => Vec::new(),
        };
        if dropped.is_empty() {
            self.install_base(base, room);
            return;
        }
        let kept: Vec<Edit> = edits
            .iter()
            .filter(|e| !dropped.iter().any(|(d, _)| d == *e))
            .cloned()
            .collect();
        self.report_status(format!(
            "the new run would drop {} of your {} edit(s): choose whether to take it",
            dropped.len(),
            edits.len()
        ));
        self.pending_run = Some(PendingRun {
            base,
            kept,
            dropped,
        });
    }

    /// Takes the held run: the edits that still apply are replayed on it, the dropped
    /// ones are listed in the status bar, and the replaced run with all its edits can be
    /// brought back ([`Self::restore_previous_run`]).
    pub fn take_pending_run(&mut self) -> Result<(), String> {
        let pending = self.pending_run.take().ok_or("no new run is waiting")?;
        self.previous_run = Some(PreviousRun {
            base: self.base_output.clone(),
            active_room: self.active_room,
            history: self.history.clone(),
            parked: self.parked.clone(),
        });
        let room = if self.active_room < pending.base.room_count() {
            self.active_room
        } else {
            self.parked.clear();
            0
        };
        self.history = History::new(pending.kept.clone(), Vec::new());
        self.install_base(pending.base, room);
        let listed: Vec<String> = pending
            .dropped
            .iter()
            .map(|(e, why)| format!("{} ({why})", e.describe()))
            .collect();
        self.report_error(format!(
            "took the new run: kept {} edit(s), dropped {}: {}; \"Back to the previous run\" brings them back",
            pending.kept.len(),
            pending.dropped.len(),
            listed.join("; ")
        ));
        Ok(())
    }

    /// Leaves the held run untaken: the current run and every edit stay.
    pub fn keep_current_run(&mut self) {
        if let Some(p) = self.pending_run.take() {
            self.report_status(format!(
                "kept the current run and its {} edit(s); the new run was not taken",
                p.kept.len() + p.dropped.len()
            ));
        }
    }

    /// Whether a taken run replaced one that [`Self::restore_previous_run`] can bring back.
    pub fn has_previous_run(&self) -> bool {
        self.previous_run.is_some()
    }

    /// Brings back the run a taken run replaced, with all its edits; the replaced one
    /// becomes the previous run in turn.
    pub fn restore_previous_run(&mut self) -> Result<(), String> {
        let previous = self
            .previous_run
            .take()
            .ok_or("no previous run to go back to")?;
        let now = PreviousRun {
            base: self.base_output.clone(),
            active_room: self.active_room,
            history: std::mem::replace(&mut self.history, previous.history),
            parked: std::mem::replace(&mut self.parked, previous.parked),
        };
        self.active_room = previous.active_room;
        match previous.base {
            Some(base) => self.install_base(base, previous.active_room),
            None => {
                self.base_output = None;
                self.result = None;
                self.bump_data();
            }
        }
        self.previous_run = Some(now);
        self.report_status(format!(
            "back to the previous run with its {} edit(s)",
            self.history.applied().len()
        ));
        Ok(())
    }

    /// Installs `base` with room `room` first and replays the history on it.
    fn install_base(&mut self, base: Arc<RunOutput>, room: usize) {
        self.active_room = room;
        let count = base.room_count();
        self.parked.retain(|r, _| *r < count);
        // `room` is within the run's rooms (the callers check), so this cannot fail;
        // room 1 stands in should it ever.
        let installed = base
            .shared_with_first_room(room)
            .unwrap_or_else(|_| base.clone());
        drop_off_ui_thread(self.base_output.replace(base));
        self.install(installed);
    }

    /// Why the last finished run grouped its photos into its rooms (none before a run).
    pub fn room_grouping(&self) -> Option<&crate::layout::rooms::RoomGrouping> {
        self.base_output.as_ref().map(|b| &b.room_grouping)
    }

    /// The rooms of the last finished run, each as its views, in the run's order (one for
    /// one room; none before a run).
    pub fn rooms(&self) -> Vec<Vec<usize>> {
        self.base_output
            .as_ref()
            .map(|b| b.rooms().into_iter().map(|(v, _, _)| v.to_vec()).collect())
            .unwrap_or_default()
    }

    /// Makes room `k` of the run the one inspected and edited: the current room's edit
    /// list is kept aside (and saved in the session), room `k`'s is taken up.
    pub fn select_room(&mut self, k: usize) -> Result<(), String> {
        let base = self
            .base_output
            .clone()
            .ok_or("no rooms to choose from: run the pipeline first")?;
        if k == self.active_room {
            return Ok(());
        }
        let installed = base.shared_with_first_room(k).map_err(|e| e.to_string())?;
        let history = std::mem::take(&mut self.history);
        if !history.applied().is_empty() || !history.undone().is_empty() {
            self.parked.insert(self.active_room, history);
        }
        self.history = self.parked.remove(&k).unwrap_or_default();
        self.active_room = k;
        self.report_status(format!("room {} of {}", k + 1, base.room_count()));
        self.room_generation += 1;
        self.install(installed);
        Ok(())
    }

    /// Takes `output` (the run with the active room first) and replays the history's
    /// edits on it; an edit that does not apply is left out (the callers ask first) and
    /// said in the status bar.
    fn install(&mut self, output: Arc<RunOutput>) {
        let edits = self.history.applied().to_vec();
        let (kept, dropped, (clusters, layout, rekinded)) = replay_keeping(&output, &edits);
        let undone = if dropped.is_empty() {
            self.history.undone().to_vec()
        } else {
            Vec::new()
        };
        self.history = History::new(kept, undone);
        let replaced = self.result.replace(Reconstruction {
            output,
            clusters,
            layout,
            rekinded,
        });
        drop_off_ui_thread((replaced, std::mem::take(&mut self.partial)));
        self.selection = Selection::default();
        if !dropped.is_empty() {
            let listed: Vec<String> = dropped
                .iter()
                .map(|(e, why)| format!("{} ({why})", e.describe()))
                .collect();
            self.report_error(format!(
                "{} edit(s) no longer apply and were left out: {}",
                dropped.len(),
                listed.join("; ")
            ));
        }
        self.bump_data();
    }

    fn bump_data(&mut self) {
        self.data_generation += 1;
        self.style_generation += 1;
    }

    /// Re-derives clusters and layout from the base run and the history's applied edits.
    fn rebuild(&mut self) -> Result<(), String> {
        let Some(result) = &mut self.result else {
            return Err("nothing to edit: run the pipeline first".into());
        };
        let mut rekinded = result.rekinded.clone();
        let (clusters, layout) = edited_run(&result.output, self.history.applied(), &mut rekinded)
            .map_err(|e| e.to_string())?;
        result.clusters = clusters;
        result.layout = layout;
        result.rekinded = rekinded;
        // Selected clusters that no longer exist are dropped.
        let ids: BTreeSet<usize> = result.clusters.segments.iter().map(|s| s.cluster).collect();
        self.selection.clusters.retain(|c| ids.contains(c));
        if let Some(s) = self.selection.segment
            && !result.clusters.segments.iter().any(|x| x.region == s)
        {
            self.selection.segment = None;
        }
        if let Some(w) = self.selection.wall
            && !layout_walls(&result.layout).iter().any(|(r, _)| *r == w)
        {
            self.selection.wall = None;
        }
        self.bump_data();
        Ok(())
    }

    /// The layout `edit` would give after the applied edits, without recording it (the
    /// bird's-eye's preview while a handle is dragged); the error says why it would be
    /// refused.
    pub fn preview(&self, edit: &Edit) -> Result<Layout, String> {
        let result = self
            .result
            .as_ref()
            .ok_or("nothing to edit: run the pipeline first")?;
        let mut edits = self.history.applied().to_vec();
        edits.push(edit.clone());
        let mut rekinded = result.rekinded.clone();
        edited_run(&result.output, &edits, &mut rekinded)
            .map(|(_, layout)| layout)
            .map_err(|e| e.to_string())
    }

    /// The id the next wall drawn by hand gets: one past every drawn id in the history.
    pub fn next_drawn_id(&self) -> usize {
        self.history
            .applied()
            .iter()
            .filter_map(|e| match e {
                Edit::AddWall { id, .. } => Some(id + 1),
                _ => None,
            })
            .max()
            .unwrap_or(0)
    }

    /// Selects a wall of the layout (and, for a detected one, its cluster and a segment
    /// of it); `None` clears the selection.
    pub fn select_wall(&mut self, wall: Option<WallRef>) {
        self.selection = Selection::default();
        if let Some(WallRef::Region(region)) = wall {
            self.select_segment(region, false);
        }
        self.selection.wall = wall;
        self.style_generation += 1;
    }

    /// Delete: removes the selected wall of the layout, or else marks the selected
    /// segment as not a wall.
    pub fn delete_selected(&mut self) -> Result<(), String> {
        match self.selection.wall {
            Some(wall) => {
                self.edit(Edit::DeleteWall { wall })?;
                self.selection = Selection::default();
                self.style_generation += 1;
                Ok(())
            }
            None => self.not_wall_selected(),
        }
    }

    /// The kind of a view region as the layout takes it: the last kind edit of it, else
    /// f1's class.
    pub fn region_kind(&self, region: RegionRef) -> Option<RegionKind> {
        let edited = self.history.applied().iter().rev().find_map(|e| match e {
            Edit::SetKind { region: r, kind } if *r == region => Some(*kind),
            _ => None,
        });
        if edited.is_some() {
            return edited;
        }
        let detections = self
            .result
            .as_ref()
            .map(|r| &r.output.detections)
            .or(self.partial.detections.as_deref())?;
        let kind = detections
            .get(region.view)?
            .regions
            .iter()
            .find(|r| r.id == region.region)?
            .kind;
        Some(match kind {
            PlaneKind::Wall => RegionKind::Wall,
            PlaneKind::Floor => RegionKind::Floor,
            PlaneKind::Ceiling => RegionKind::Ceiling,
        })
    }

    /// Applies a new edit (and re-assembles at once); on failure nothing changes. A kind
    /// edit that gives a region the kind it has already is refused (no edit without effect).
    pub fn edit(&mut self, edit: Edit) -> Result<(), String> {
        if let Edit::SetKind { region, kind } = edit
            && self.region_kind(region) == Some(kind)
        {
            return Err(format!(
                "view {} region {} is {} already",
                region.view,
                region.region,
                kind.name()
            ));
        }
        let description = edit.describe();
        let before = self.history.clone();
        let layout_before = self.result.as_ref().map(|r| r.layout.clone());
        self.history.push(edit);
        if let Err(e) = self.rebuild() {
            self.history = before;
            return Err(e);
        }
        self.report_with_consequences(description, layout_before);
        Ok(())
    }

    /// Reports `what` followed by what it did to the layout since `before`
    /// ([`crate::model::describe_change`]: walls removed or added, gaps, area), as a
    /// warning when it lost something, so that no edit changes the room silently.
    fn report_with_consequences(&mut self, what: String, before: Option<Layout>) {
        let change = match (before, &self.result) {
            (Some(before), Some(result)) => crate::model::describe_change(&before, &result.layout),
            _ => Default::default(),
        };
        if change.said.is_empty() {
            self.report_status(what);
        } else if change.warns {
            self.report_warning(format!("{what}: {}", change.said.join("; ")));
        } else {
            self.report_status(format!("{what}: {}", change.said.join("; ")));
        }
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) -> Result<(), String> {
        let Some(edit) = self.history.undo().map(Edit::describe) else {
            return Err("nothing to undo".into());
        };
        let layout_before = self.result.as_ref().map(|r| r.layout.clone());
        self.rebuild()?;
        self.report_with_consequences(format!("undid: {edit}"), layout_before);
        Ok(())
    }

    /// Redoes the next undone edit.
    pub fn redo(&mut self) -> Result<(), String> {
        let Some(edit) = self.history.redo().map(Edit::describe) else {
            return Err("nothing to redo".into());
        };
        let layout_before = self.result.as_ref().map(|r| r.layout.clone());
        self.rebuild()?;
        self.report_with_consequences(format!("redid: {edit}"), layout_before);
        Ok(())
    }

    /// A segment of each selected cluster.
    fn representatives(&self) -> Vec<RegionRef> {
        let Some(result) = &self.result else {
            return Vec::new();
        };
        self.selection
            .clusters
            .iter()
            .filter_map(|c| result.clusters.segments.iter().find(|s| s.cluster == *c))
            .map(|s| s.region)
            .collect()
    }

    /// Merges the selected clusters.
    pub fn merge_selected(&mut self) -> Result<(), String> {
        let regions = self.representatives();
        if regions.len() < 2 {
            return Err("select at least two wall clusters to merge (Ctrl+click)".into());
        }
        self.edit(Edit::Merge { regions })?;
        if let Some(result) = &self.result {
            let merged: BTreeSet<usize> = self
                .selection
                .clusters
                .iter()
                .filter(|c| result.clusters.segments.iter().any(|s| s.cluster == **c))
                .copied()
                .collect();
            self.selection.clusters = merged;
        }
        Ok(())
    }

    fn selected_segment(&self, what: &str) -> Result<RegionRef, String> {
        self.selection
            .segment
            .ok_or_else(|| format!("select a wall segment to {what} (click it)"))
    }

    /// Splits the selected segment out into a cluster of its own.
    pub fn split_selected(&mut self) -> Result<(), String> {
        let region = self.selected_segment("split out")?;
        self.edit(Edit::Split { region })?;
        self.select_segment(region, false);
        Ok(())
    }

    /// Moves the selected segment into cluster `to`.
    pub fn move_selected_to(&mut self, to: usize) -> Result<(), String> {
        let region = self.selected_segment("move")?;
        let target = self
            .result
            .as_ref()
            .and_then(|r| r.clusters.segments.iter().find(|s| s.cluster == to))
            .map(|s| s.region)
            .ok_or_else(|| format!("there is no wall cluster {to}"))?;
        self.edit(Edit::Move { region, to: target })?;
        self.select_segment(region, false);
        Ok(())
    }

    /// Marks the selected segment's region as not a wall.
    pub fn not_wall_selected(&mut self) -> Result<(), String> {
        let region = self.selected_segment("mark as not a wall")?;
        self.edit(Edit::NotWall { region })?;
        self.selection.segment = None;
        Ok(())
    }

    /// Selects a segment and its cluster; with `toggle`, adds or removes the cluster
    /// from the selection instead of replacing it.
    pub fn select_segment(&mut self, region: RegionRef, toggle: bool) {
        let cluster = self.result.as_ref().and_then(|r| {
            r.clusters
                .segments
                .iter()
                .find(|s| s.region == region)
                .map(|s| s.cluster)
        });
        self.select_cluster(cluster, toggle);
        self.selection.segment = cluster.map(|_| region);
    }

    /// Selects a cluster (`None` clears the selection unless toggling).
    pub fn select_cluster(&mut self, cluster: Option<usize>, toggle: bool) {
        match (cluster, toggle) {
            (Some(c), true) => {
                if !self.selection.clusters.remove(&c) {
                    self.selection.clusters.insert(c);
                }
            }
            (Some(c), false) => {
                self.selection.clusters = BTreeSet::from([c]);
            }
            (None, true) => {}
            (None, false) => self.selection = Selection::default(),
        }
        self.style_generation += 1;
    }

    /// Replaces the selection with the clusters of these segments.
    pub fn select_segments(&mut self, regions: &[RegionRef], add: bool) {
        let Some(result) = &self.result else { return };
        let clusters: BTreeSet<usize> = result
            .clusters
            .segments
            .iter()
            .filter(|s| regions.contains(&s.region))
            .map(|s| s.cluster)
            .collect();
        if add {
            self.selection.clusters.extend(clusters);
        } else {
            self.selection.clusters = clusters;
        }
        self.selection.segment = regions.first().copied();
        self.style_generation += 1;
    }

    /// The session as it stands.
    pub fn session(&self) -> Option<SessionFile> {
        let loaded = self.loaded.as_ref()?;
        let mut s = SessionFile::new(loaded.input.clone(), self.options.clone());
        s.edits = self.history.applied().to_vec();
        s.undone = self.history.undone().to_vec();
        s.room = self.active_room;
        s.other_rooms = self
            .parked
            .iter()
            .map(|(room, history)| RoomEdits {
                room: *room,
                edits: history.applied().to_vec(),
                undone: history.undone().to_vec(),
            })
            .collect();
        Some(s)
    }

    /// Saves the session to `path`.
    pub fn save_session(&self, path: &Path) -> Result<(), String> {
        let session = self.session().ok_or("nothing to save: no input is open")?;
        write_session(path, &session).map_err(|e| e.to_string())
    }

    /// Saves the session to its own path (after every edit).
    pub fn autosave(&self) -> Result<(), String> {
        self.save_session(&self.session_path)
    }

    /// Every room's views and layout as edited, in the run's order, for a capture of
    /// several rooms (empty for one): the active room's as shown, the others' with their
    /// kept edit lists replayed.
    fn room_layouts(&self) -> Result<Vec<(Vec<usize>, Layout)>, String> {
        let (Some(base), Some(result)) = (&self.base_output, &self.result) else {
            return Ok(Vec::new());
        };
        if base.room_count() < 2 {
            return Ok(Vec::new());
        }
        (0..base.room_count())
            .map(|r| {
                if r == self.active_room {
                    return Ok((result.output.room_views.clone(), result.layout.clone()));
                }
                let output = base.with_first_room(r).map_err(|e| e.to_string())?;
                let layout = match self.parked.get(&r) {
                    Some(h) if !h.applied().is_empty() => {
                        edited_run(&output, h.applied(), &mut None)
                            .map_err(|e| format!("room {}: {e}", r + 1))?
                            .1
                    }
                    _ => output.layout.clone(),
                };
                Ok((output.room_views.clone(), layout))
            })
            .collect()
    }

    /// Exports the corrected layout into `export_dir`: `layout.json`, `layout.obj`,
    /// `layout.glb`, `cloud.ply`, `floorplan.svg`, `floorplan.dxf`, `colmap/` and
    /// `transforms.json`, all or none.
    pub fn export(&self) -> Result<PathBuf, String> {
        self.export_work()?()
    }

    /// The export as work that owns its data, to run on another thread: it writes what the
    /// layout is now, whatever is edited meanwhile.
    pub fn export_work(
        &self,
    ) -> Result<impl FnOnce() -> Result<PathBuf, String> + Send + 'static, String> {
        let result = self
            .result
            .as_ref()
            .ok_or("nothing to export: run the pipeline first")?;
        let loaded = self
            .loaded
            .as_ref()
            .ok_or("nothing to export: no input is open")?;
        let (dir, layout, room, output, edits) = (
            self.export_dir.clone(),
            result.layout.clone(),
            loaded.room.clone(),
            result.output.clone(),
            self.history.applied().to_vec(),
        );
        let rooms = self.room_layouts().map_err(|e| format!("export: {e}"))?;
        let shown = self.active_room;
        Ok(move || {
            let listed: Vec<(&[usize], &Layout)> =
                rooms.iter().map(|(v, l)| (v.as_slice(), l)).collect();
            let rooms = (!listed.is_empty()).then_some((listed.as_slice(), shown));
            crate::io::export::write_layout(&dir, &layout, &room, &output.scene, &edits, rooms)
                .map_err(|e| format!("export: {e}"))?;
            Ok(dir)
        })
    }
}

/// The edits of `edits` that apply to `output` in order (each tried on those kept before
/// it), the others with why, and the edited clusters, layout and kind cache.
#[allow(clippy::type_complexity)]
fn replay_keeping(
    output: &RunOutput,
    edits: &[Edit],
) -> (
    Vec<Edit>,
    Vec<(Edit, String)>,
    (Clusters, Layout, Option<Rekinded>),
) {
    let mut rekinded = None;
    if let Ok((c, l)) = edited_run(output, edits, &mut rekinded) {
        return (edits.to_vec(), Vec::new(), (c, l, rekinded));
    }
    let mut kept: Vec<Edit> = Vec::new();
    let mut dropped = Vec::new();
    let mut result = (output.clusters.clone(), output.layout.clone(), None);
    for edit in edits {
        kept.push(edit.clone());
        let mut cache = result.2.clone();
        match edited_run(output, &kept, &mut cache) {
            Ok((c, l)) => result = (c, l, cache),
            Err(e) => {
                kept.pop();
                dropped.push((edit.clone(), e.to_string()));
            }
        }
    }
    (kept, dropped, result)
}

/// The walls of a layout as edits name them ([`WallRef`]: a drawn wall by its id, a
/// detected one by its first member region), with their geometry, in plane order.
pub fn layout_walls(layout: &Layout) -> Vec<(WallRef, WallGeometry)> {
    layout
        .planes
        .iter()
        .filter_map(|p| Some((crate::model::wall_ref_of(p)?, p.wall?)))
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;

    /// A two-room flat run once: the state shows room 1, switches to room 2 with its own
    /// edit list, keeps both rooms' edits in the session and in a reopened one, and exports
    /// both rooms with room 2 as the file's own layout.
    #[test]
    fn a_flat_is_inspected_and_edited_room_by_room() {
        use crate::synth::{Shape, SynthOptions, generate_flat};
        let options = SynthOptions {
            views: 4..=4,
            width: 640,
            height: 360,
            focal_px: 381.0,
            shapes: vec![Shape::Rectangle],
            ..SynthOptions::default()
        };
        let room = generate_flat(3, 0, &options, 2)
            .unwrap()
            .to_room_input()
            .unwrap();
        let output = crate::pipeline::run(
            &room,
            &RunOptions::default(),
            &|_, _| {},
            &std::sync::atomic::AtomicBool::new(false),
        )
        .unwrap();
        assert_eq!(
            output.room_count(),
            2,
            "{:?}",
            output
                .rooms()
                .iter()
                .map(|r| r.0.to_vec())
                .collect::<Vec<_>>()
        );
        let dir = tempfile::tempdir().unwrap();
        let mut state = AppState::new(dir.path().join("s.roomlayout.json"), dir.path().join("out"));
        let loaded = Loaded {
            input: SessionInput::Path {
                path: dir.path().join("flat"),
            },
            room: Arc::new(room),
            source: Arc::new(InputSource::Photos),
        };
        state.set_loaded(loaded.clone(), None);
        state.set_output(output.clone());
        let rooms = state.rooms();
        assert_eq!(rooms.len(), 2);
        assert_eq!(state.active_room, 0);
        let shown = |s: &AppState| s.result.as_ref().unwrap().output.room_views.clone();
        assert_eq!(shown(&state), rooms[0]);
        // An edit on room 1: a wall marked as not a wall.
        let first_wall = |s: &AppState| s.result.as_ref().unwrap().clusters.segments[0].region;
        let walls = |s: &AppState| s.result.as_ref().unwrap().layout.counts().0;
        let room1_walls = walls(&state);
        let region1 = first_wall(&state);
        state.edit(Edit::NotWall { region: region1 }).unwrap();
        assert_eq!(state.history.applied().len(), 1);
        // Room 2: its own views and clusters, no edits yet; an edit of room 1's views is refused.
        state.select_room(1).unwrap();
        assert_eq!(state.active_room, 1);
        assert_eq!(shown(&state), rooms[1]);
        assert!(state.history.applied().is_empty());
        let region2 = first_wall(&state);
        assert!(rooms[1].contains(&region2.view));
        state.edit(Edit::NotWall { region: region2 }).unwrap();
        assert!(state.edit(Edit::Split { region: region1 }).is_err());
        // The session holds both rooms' edits.
        let session = state.session().unwrap();
        assert_eq!(session.room, 1);
        assert_eq!(session.edits, vec![Edit::NotWall { region: region2 }]);
        assert_eq!(session.other_rooms.len(), 1);
        assert_eq!(session.other_rooms[0].room, 0);
        assert_eq!(
            session.other_rooms[0].edits,
            vec![Edit::NotWall { region: region1 }]
        );
        // Export: both rooms, each as edited; the file's own layout is room 2's.
        let exported = state.export().unwrap();
        let file = crate::io::export::read_layout_file(&exported.join("layout.json")).unwrap();
        assert_eq!(file.rooms.len(), 2);
        assert_eq!(file.room, 1);
        assert_eq!(file.rooms[1].planes, file.planes);
        assert_eq!(file.edits, vec![Edit::NotWall { region: region2 }]);
        let room1_exported = file.rooms[0]
            .planes
            .iter()
            .filter(|p| p.kind == PlaneKind::Wall)
            .count();
        // Back to room 1: its edit is there again.
        state.select_room(0).unwrap();
        assert_eq!(
            state.history.applied(),
            &[Edit::NotWall { region: region1 }]
        );
        assert_eq!(walls(&state), room1_exported);
        // A reopened session puts every room's edits back after the run.
        let mut reopened = AppState::new(
            dir.path().join("t.roomlayout.json"),
            dir.path().join("out2"),
        );
        reopened.set_loaded(loaded, Some(session));
        reopened.set_output(output);
        assert_eq!(reopened.active_room, 1);
        assert_eq!(
            reopened.history.applied(),
            &[Edit::NotWall { region: region2 }]
        );
        reopened.select_room(0).unwrap();
        assert_eq!(
            reopened.history.applied(),
            &[Edit::NotWall { region: region1 }]
        );
        assert!(room1_walls >= walls(&reopened));
        assert!(reopened.select_room(2).is_err());
    }
}
