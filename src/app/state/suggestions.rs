//! Doors and windows suggested from the views' sensor depth
//! ([`crate::edit::suggest_openings`]), worked out off the UI thread and offered in the
//! side bar and the plan: each is accepted (an [`Edit::AddOpening`], with undo) or
//! rejected by the user; none is ever added by itself.

use std::sync::mpsc::{Receiver, TryRecvError};

use super::*;
use crate::edit::suggest_openings::{SuggestedOpening, suggest_openings, view_depths};

/// The suggestions on offer and one being worked out.
#[derive(Default)]
pub struct Suggestions {
    /// Those not yet accepted or rejected.
    pub offered: Vec<SuggestedOpening>,
    /// The [`AppState::data_generation`] they were found on (an edit since may have moved
    /// their walls: accepting one then checks it again).
    pub found_on: u64,
    pending: Option<Receiver<Result<Vec<SuggestedOpening>, String>>>,
}

impl Suggestions {
    /// Whether they are being worked out.
    pub fn pending(&self) -> bool {
        self.pending.is_some()
    }
}

impl AppState {
    /// Whether the loaded input has a sensor depth to suggest openings from, and a run.
    pub fn can_suggest_openings(&self) -> bool {
        self.result.is_some()
            && self
                .loaded
                .as_ref()
                .is_some_and(|l| l.room.views.iter().any(|v| v.sensor_depth.is_some()))
    }

    /// Starts working out the suggestions for the layout as it stands (on a worker
    /// thread; [`Self::poll_suggestions`] takes them).
    pub fn start_suggesting_openings(&mut self) -> Result<(), String> {
        let (Some(result), Some(loaded)) = (&self.result, &self.loaded) else {
            return Err("run the pipeline first".into());
        };
        if !self.can_suggest_openings() {
            return Err(format!(
                "{} has no sensor depth (a Structured3D depth.png) to suggest doors and windows from",
                loaded.room.name
            ));
        }
        let (room, layout) = (loaded.room.clone(), result.layout.clone());
        let views = result.views().to_vec();
        let (sender, receiver) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let found = view_depths(&room)
                .map(|depths| suggest_openings(&layout, &views, &depths))
                .map_err(|e| e.to_string());
            // The receiver may be gone (a new run): nothing to tell then.
            let _ = sender.send(found);
        });
        self.suggestions = Suggestions {
            offered: Vec::new(),
            found_on: self.data_generation,
            pending: Some(receiver),
        };
        self.report_status("looking for doors and windows in the sensor depth…");
        Ok(())
    }

    /// Takes finished suggestions (and says how many); true while they are still being
    /// worked out.
    pub fn poll_suggestions(&mut self) -> bool {
        let Some(receiver) = &self.suggestions.pending else {
            return false;
        };
        let found = match receiver.try_recv() {
            Err(TryRecvError::Empty) => return true,
            Err(TryRecvError::Disconnected) => Err("the suggestion worker stopped".to_string()),
            Ok(found) => found,
        };
        self.suggestions.pending = None;
        match found {
            Ok(found) => {
                let listed: Vec<String> = found
                    .iter()
                    .map(|s| s.opening.kind.name().to_string())
                    .collect();
                self.report_status(if found.is_empty() {
                    "the sensor depth suggests no door or window".to_string()
                } else {
                    format!(
                        "the sensor depth suggests {} opening(s) ({}): accept or reject each in the side bar",
                        found.len(),
                        listed.join(", ")
                    )
                });
                self.suggestions.offered = found;
            }
            Err(e) => self.report_error(format!("suggesting openings: {e}")),
        }
        self.style_generation += 1;
        false
    }

    /// Accepts suggestion `k`: it becomes an opening edit (checked against the walls as
    /// they are now) and leaves the offer.
    pub fn accept_suggestion(&mut self, k: usize) -> Result<(), String> {
        let Some(suggested) = self.suggestions.offered.get(k) else {
            return Err(format!("there is no suggestion {k}"));
        };
        let mut opening = suggested.opening;
        opening.id = self.next_opening_id();
        self.edit(Edit::AddOpening { opening })?;
        self.suggestions.offered.remove(k);
        Ok(())
    }

    /// Rejects suggestion `k`: it leaves the offer, nothing else changes.
    pub fn reject_suggestion(&mut self, k: usize) -> Result<(), String> {
        if k >= self.suggestions.offered.len() {
            return Err(format!("there is no suggestion {k}"));
        }
        let rejected = self.suggestions.offered.remove(k);
        self.report_status(format!(
            "rejected the suggested {} ({} of them left)",
            rejected.opening.kind.name(),
            self.suggestions.offered.len()
        ));
        Ok(())
    }
}
