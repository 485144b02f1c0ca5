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
use crate::pipeline::{KindEditedRun, Partial, RunOutput, edited_run};

mod editing;
mod files;
mod runs;
pub mod suggestions;
#[cfg(test)]
mod tests;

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
    pub kind_edited: Option<KindEditedRun>,
    /// The annotated doors and windows a photo shows, in the run's world frame and unit
    /// (empty without ground truth): drawn dashed beside the layout's own.
    pub truth_openings: Vec<crate::eval::PredictedOpening>,
}

impl Reconstruction {
    /// g1's views the edits apply to: the run's, or those with the edited kinds.
    pub fn views(&self) -> &[ViewPlanes] {
        match &self.kind_edited {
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
    /// The selected opening's id (the openings tool): the target of its side handles,
    /// Delete, F (flip a door's swing) and K (its next kind).
    pub opening: Option<usize>,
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
    /// Doors and windows the sensor depth suggests, offered to accept or reject.
    pub suggestions: suggestions::Suggestions,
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
            suggestions: Default::default(),
        }
    }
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
