//! Taking runs in: an opened input, each stage's partial output, a finished run (kept
//! beside the one it replaces until the edits are settled), and the room shown.

use super::*;

impl AppState {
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
    pub(super) fn install_base(&mut self, base: Arc<RunOutput>, room: usize) {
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

    /// The annotated openings of the loaded room in `output`'s frame (none without
    /// ground truth); a failure to map them is said in the status bar, not hidden.
    fn truth_openings_of(&mut self, output: &RunOutput) -> Vec<crate::eval::PredictedOpening> {
        let Some(loaded) = &self.loaded else {
            return Vec::new();
        };
        let poses_given = self.options.poses == crate::model::PoseSource::GroundTruth;
        match crate::eval::truth_openings_in_run(&loaded.room, output, poses_given) {
            Ok(openings) => openings,
            Err(e) => {
                self.report_warning(format!(
                    "the annotated doors and windows are not shown: {e}"
                ));
                Vec::new()
            }
        }
    }

    /// Takes `output` (the run with the active room first) and replays the history's
    /// edits on it; an edit that does not apply is left out (the callers ask first) and
    /// said in the status bar.
    pub(super) fn install(&mut self, output: Arc<RunOutput>) {
        let edits = self.history.applied().to_vec();
        let (kept, dropped, (clusters, layout, kind_edited)) = replay_keeping(&output, &edits);
        let undone = if dropped.is_empty() {
            self.history.undone().to_vec()
        } else {
            Vec::new()
        };
        self.history = History::new(kept, undone);
        let truth_openings = self.truth_openings_of(&output);
        // Suggestions were for the layout this run replaces.
        self.suggestions = Default::default();
        let replaced = self.result.replace(Reconstruction {
            output,
            clusters,
            layout,
            kind_edited,
            truth_openings,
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

    pub(super) fn bump_data(&mut self) {
        self.data_generation += 1;
        self.style_generation += 1;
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
    (Clusters, Layout, Option<KindEditedRun>),
) {
    let mut kind_edited = None;
    if let Ok((c, l)) = edited_run(output, edits, &mut kind_edited) {
        return (edits.to_vec(), Vec::new(), (c, l, kind_edited));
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
