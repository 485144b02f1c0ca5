//! Background jobs (open, run) and the open/export actions: what the app hands the
//! worker and what it does with the answers.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::RoomLayoutApp;
use super::state::AppState;
use super::worker::{Event, Job};
use super::writer::WriteKind;
use crate::io::session::{SESSION_SUFFIX, SessionInput};
use crate::pipeline::Stage;

/// What a folder dialog was opened for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum DialogPurpose {
    /// The input to open (a folder).
    Open,
    /// Input files to open: several photos as one room, or one file.
    OpenFiles,
    /// The pointmap network's `.onnx` (or split graphs' encoder).
    PointmapModel,
    /// Split graphs' decoder `.onnx`.
    PointmapDecoder,
    /// The detector's `.onnx`.
    DetectorModel,
    /// The export folder.
    ExportFolder,
}

/// What a dialog picks.
#[derive(Clone, Copy)]
enum Picks {
    /// One folder.
    Folder,
    /// One `.onnx` file.
    OnnxFile,
    /// One or more input files.
    InputFiles,
}

/// A folder dialog waiting for its answer.
pub(super) struct PendingDialog {
    purpose: DialogPurpose,
    receiver: std::sync::mpsc::Receiver<Option<Vec<PathBuf>>>,
    /// When it was asked for.
    asked: Instant,
}

/// A dialog that answers "nothing picked" sooner than this after it was asked for was
/// taken as never shown: no one cancels a dialog that fast.
const DIALOG_AT_ONCE: std::time::Duration = std::time::Duration::from_millis(500);

/// Why no file dialog appeared, when a dialog answered nothing `elapsed` after it was
/// asked for and that is too soon for a person to have cancelled it (rfd asks the desktop
/// portal's file chooser over D-Bus, then falls back to `zenity`; where neither answers it
/// gives nothing at once). `zenity_found`: whether `zenity` is on the `PATH`.
pub(super) fn no_dialog_reason(elapsed: std::time::Duration, zenity_found: bool) -> Option<String> {
    (elapsed < DIALOG_AT_ONCE).then(|| {
        let why = if zenity_found {
            "no desktop portal answered and zenity gave nothing"
        } else {
            "no desktop portal's file chooser answered and zenity is not installed"
        };
        format!(
            "no file dialog could be shown ({why}): type the path in the field instead; \
             for dialogs, install xdg-desktop-portal-gtk (or zenity) in the desktop session"
        )
    })
}

/// Whether `program` is an executable file in a folder of the `PATH`.
fn on_path(program: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|paths| std::env::split_paths(&paths).any(|dir| dir.join(program).is_file()))
}

/// Progress of the run in flight, per stage.
#[derive(Default)]
pub(super) struct RunProgress {
    pub(super) started: Option<Instant>,
    pub(super) stages: Vec<(Stage, f64, Instant)>,
}

impl RunProgress {
    pub(super) fn update(&mut self, stage: Stage, fraction: f64) {
        match self.stages.iter_mut().find(|s| s.0 == stage) {
            Some(s) => s.1 = s.1.max(fraction),
            None => self.stages.push((stage, fraction, Instant::now())),
        }
    }
}

impl RoomLayoutApp {
    /// Hands a job to the worker; an error when the worker is gone.
    fn submit(&mut self, job: Job) -> Option<u64> {
        match self.worker.submit(job) {
            Ok(n) => Some(n),
            Err(e) => {
                self.state.report_error(e);
                None
            }
        }
    }

    /// Opens a path in the background; the current room stays until it has opened.
    pub fn open(&mut self, path: PathBuf) {
        self.open_text = path.display().to_string();
        self.run_job = None;
        self.open_job = self.submit(Job::Open(path));
        self.run_after_open = true;
    }

    /// Opens files dropped on the window or picked together: one path as [`Self::open`]
    /// does; several, when all are photos, as one room in name order; else says which is
    /// not a photo and opens nothing.
    pub fn open_dropped(&mut self, mut paths: Vec<PathBuf>) {
        if paths.len() == 1 {
            if let Some(path) = paths.pop() {
                self.open(path);
            }
            return;
        }
        if let Some(other) = paths.iter().find(|p| !crate::io::input::is_photo(p)) {
            self.state.report_error(format!(
                "{}: not a photo; several files open as the photos of one room (other inputs one at a time)",
                other.display()
            ));
            return;
        }
        paths.sort();
        self.open_text.clear();
        self.run_job = None;
        self.open_job = self.submit(Job::OpenPhotos(paths));
        self.run_after_open = true;
    }

    /// Opens the demo room.
    pub fn open_demo(&mut self) {
        self.run_job = None;
        self.open_job = self.submit(Job::Demo);
        self.run_after_open = true;
    }

    /// Runs the pipeline on the open input.
    pub fn start_run(&mut self) {
        let Some(loaded) = self.state.loaded.clone() else {
            self.state
                .report_error("nothing to run: open an input first");
            return;
        };
        self.progress = RunProgress {
            started: Some(Instant::now()),
            stages: Vec::new(),
        };
        self.state.partial = Default::default();
        self.run_job = self.submit(Job::Run {
            loaded,
            options: self.state.options.clone(),
        });
    }

    /// Cancels the open or run in flight.
    pub(super) fn cancel(&mut self) {
        if self.run_job.take().is_some() || self.open_job.take().is_some() {
            self.worker.cancel();
            self.state.report_status("cancelled");
        }
    }

    /// Puts `path` first in the recent inputs.
    fn remember(&mut self, path: &Path) {
        self.settings.recent.retain(|p| p != path);
        self.settings.recent.insert(0, path.to_path_buf());
        self.settings.recent.truncate(10);
    }

    /// Takes the worker's events: opened inputs, progress, stage outputs, results, errors.
    pub(super) fn handle_events(&mut self) {
        while let Some(event) = self.worker.poll() {
            match event {
                Event::Opened {
                    job,
                    loaded,
                    session,
                } if Some(job) == self.open_job => {
                    self.open_job = None;
                    if let SessionInput::Path { path } = &loaded.input {
                        let path = path.clone();
                        self.remember(&path);
                    }
                    let reopened = session.is_some();
                    self.state.set_loaded(loaded, session.map(|s| *s));
                    if reopened {
                        self.state.report_status("session reopened");
                    }
                    if self.run_after_open {
                        self.start_run();
                    }
                }
                Event::Progress {
                    job,
                    stage,
                    fraction,
                } if Some(job) == self.run_job => {
                    self.progress.update(stage, fraction);
                }
                Event::Partial { job, partial } if Some(job) == self.run_job => {
                    self.state.take_partial(partial);
                }
                Event::Notice { job, line } if Some(job) == self.run_job => {
                    self.state.report_status(line);
                }
                Event::Finished { job, output } if Some(job) == self.run_job => {
                    self.run_job = None;
                    let seconds = self
                        .progress
                        .started
                        .map(|s| s.elapsed().as_secs_f64())
                        .unwrap_or(0.0);
                    // The run's own notes (edits it could not keep) follow this line.
                    self.state
                        .report_status(format!("reconstructed in {seconds:.1} s"));
                    self.state.set_output(*output);
                }
                Event::Failed { job, message }
                    if Some(job) == self.open_job || Some(job) == self.run_job =>
                {
                    if Some(job) == self.open_job {
                        self.open_job = None;
                    } else {
                        self.run_job = None;
                    }
                    self.state.report_error(message);
                }
                _ => {} // Events of cancelled or replaced jobs.
            }
        }
    }

    /// The value, or the error shown in the status bar.
    pub(super) fn report<T>(&mut self, result: Result<T, String>) -> Option<T> {
        match result {
            Ok(v) => Some(v),
            Err(e) => {
                self.state.report_error(e);
                None
            }
        }
    }

    /// Runs an edit (or undo/redo) on the state, shows its error, and autosaves after it
    /// (in the background: the writer thread writes the sessions in order).
    pub(super) fn after_edit(&mut self, edit: impl FnOnce(&mut AppState) -> Result<(), String>) {
        let result = edit(&mut self.state);
        if self.report(result).is_some()
            && let Some(session) = self.state.session()
        {
            let path = self.state.session_path.clone();
            let queued = self.writer.submit(WriteKind::Autosave, move || {
                crate::io::session::write_session(&path, &session)
                    .map(|()| String::new())
                    .map_err(|e| e.to_string())
            });
            self.report(queued);
        }
    }

    /// Takes the finished writes: their status line, or their error in the status bar.
    pub(super) fn handle_writes(&mut self) {
        for done in self.writer.poll() {
            match (done.kind, done.result) {
                (_, Ok(status)) if status.is_empty() => {}
                (_, Ok(status)) => self.state.report_status(status),
                (WriteKind::Autosave, Err(e)) => self.state.report_error(format!("autosave: {e}")),
                (_, Err(e)) => self.state.report_error(e),
            }
        }
    }

    /// Shows a folder dialog without blocking the window (rfd's async dialog, waited on by
    /// its own thread); its answer is taken by [`Self::handle_dialog`].
    pub(super) fn pick_folder(&mut self, purpose: DialogPurpose, title: &str) {
        self.pick(purpose, title, Picks::Folder);
    }

    /// Opens a file dialog for an `.onnx` model, on a thread; answered in `handle_dialog`.
    pub(super) fn pick_model(&mut self, purpose: DialogPurpose, title: &str) {
        self.pick(purpose, title, Picks::OnnxFile);
    }

    /// Opens a file dialog for input files (photos, several at once; a pairs.npz, a
    /// cache's npz, a session), on a thread; answered in `handle_dialog`.
    pub(super) fn pick_input_files(&mut self) {
        self.pick(
            DialogPurpose::OpenFiles,
            "Open photos (several are one room), a pairs.npz, a cache's npz or a session",
            Picks::InputFiles,
        );
    }

    fn pick(&mut self, purpose: DialogPurpose, title: &str, picks: Picks) {
        if self.dialog.is_some() {
            return;
        }
        let (sender, receiver) = std::sync::mpsc::channel();
        let builder = rfd::AsyncFileDialog::new().set_title(title);
        type Answer = Option<Vec<rfd::FileHandle>>;
        let dialog: std::pin::Pin<Box<dyn std::future::Future<Output = Answer> + Send>> =
            match picks {
                Picks::OnnxFile => {
                    let one = builder.add_filter("ONNX model", &["onnx"]).pick_file();
                    Box::pin(async move { one.await.map(|h| vec![h]) })
                }
                Picks::Folder => {
                    let one = builder.pick_folder();
                    Box::pin(async move { one.await.map(|h| vec![h]) })
                }
                Picks::InputFiles => {
                    // HEIC too where this build decodes it.
                    let mut photos = vec!["jpg", "jpeg", "png", "JPG", "JPEG", "PNG"];
                    if crate::io::heic::DECODES_HEIC {
                        photos.extend(["heic", "heif", "HEIC", "HEIF"]);
                    }
                    let mut inputs = photos.clone();
                    inputs.extend(["npz", "json"]);
                    Box::pin(
                        builder
                            .add_filter("photos, pairs, caches, sessions", &inputs)
                            .add_filter("photos", &photos)
                            .add_filter("all files", &["*"])
                            .pick_files(),
                    )
                }
            };
        let spawned = std::thread::Builder::new()
            .name("roomlayout-dialog".into())
            .spawn(move || {
                let picked = pollster::block_on(dialog)
                    .map(|handles| handles.iter().map(|h| h.path().to_path_buf()).collect());
                let _ = sender.send(picked);
            });
        match spawned {
            Ok(_) => {
                self.dialog = Some(PendingDialog {
                    purpose,
                    receiver,
                    asked: Instant::now(),
                });
            }
            Err(e) => self.state.report_error(format!("the file dialog: {e}")),
        }
    }

    /// Takes a dialog's answer, when it has one.
    pub(super) fn handle_dialog(&mut self) {
        let Some(pending) = &self.dialog else { return };
        let picked = match pending.receiver.try_recv() {
            Ok(picked) => picked,
            Err(std::sync::mpsc::TryRecvError::Empty) => return,
            Err(std::sync::mpsc::TryRecvError::Disconnected) => None,
        };
        let (purpose, asked) = (pending.purpose, pending.asked);
        self.dialog = None;
        // Several files are photos of one room; the other purposes take one path.
        if let (DialogPurpose::OpenFiles, Some(paths)) = (purpose, &picked)
            && !paths.is_empty()
        {
            self.open_dropped(paths.clone());
            return;
        }
        let picked = picked.and_then(|paths| paths.into_iter().next());
        if picked.is_none()
            && let Some(reason) = no_dialog_reason(asked.elapsed(), on_path("zenity"))
        {
            self.state.report_error(reason);
            // The field that takes the path instead gets the keyboard (the model fields
            // sit in the Settings, which may be closed: they are named in the message).
            self.focus_path = match purpose {
                DialogPurpose::Open | DialogPurpose::OpenFiles => Some(DialogPurpose::Open),
                DialogPurpose::ExportFolder => Some(purpose),
                _ => None,
            };
            return;
        }
        match (purpose, picked) {
            (DialogPurpose::Open | DialogPurpose::OpenFiles, Some(path)) => self.open(path),
            (DialogPurpose::ExportFolder, Some(dir)) => {
                self.export_text = dir.display().to_string();
            }
            (DialogPurpose::PointmapModel, Some(p)) => {
                self.settings.backend.pointmap_model = p.display().to_string();
                self.backend_changed();
            }
            (DialogPurpose::PointmapDecoder, Some(p)) => {
                self.settings.backend.pointmap_decoder = p.display().to_string();
                self.backend_changed();
            }
            (DialogPurpose::DetectorModel, Some(p)) => {
                self.settings.backend.detector_model = p.display().to_string();
                self.backend_changed();
            }
            (_, None) => {}
        }
    }

    /// Opens the path typed in the side bar, or one picked in a dialog when none is typed.
    pub(super) fn open_typed_or_picked(&mut self) {
        let typed = self.open_text.trim().to_string();
        if !typed.is_empty() {
            self.open(PathBuf::from(typed));
        } else {
            self.pick_folder(
                DialogPurpose::Open,
                "Open a photo folder, Structured3D room, pairs.npz or session",
            );
        }
    }

    /// Exports the layout to the folder typed in the side bar, in the background.
    pub(super) fn export(&mut self) {
        self.state.export_dir = PathBuf::from(self.export_text.trim());
        if let Some(work) = self.report(self.state.export_work()) {
            let queued = self.writer.submit(WriteKind::Export, move || {
                work().map(|dir| format!("exported to {}", dir.display()))
            });
            self.report(queued);
        }
    }

    /// Saves the session (input, settings, edits) as `<room><SESSION_SUFFIX>` in the
    /// export folder.
    pub(super) fn save_session(&mut self) {
        let path = self.state.export_dir.join(format!(
            "{}{}",
            self.state
                .loaded
                .as_ref()
                .map(|l| sanitize(&l.room.name))
                .unwrap_or_else(|| "room".into()),
            SESSION_SUFFIX
        ));
        let Some(session) = self.report(
            self.state
                .session()
                .ok_or_else(|| "nothing to save: no input is open".to_string()),
        ) else {
            return;
        };
        let queued = self.writer.submit(WriteKind::Session, move || {
            crate::io::session::write_session(&path, &session)
                .map(|()| format!("session saved to {}", path.display()))
                .map_err(|e| e.to_string())
        });
        self.report(queued);
    }
}

/// A file-name-safe form of a room name.
fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;
    use std::time::Duration;

    #[test]
    fn a_dialog_that_answers_nothing_at_once_was_not_shown_and_says_the_fix() {
        let said = no_dialog_reason(Duration::from_millis(30), false).unwrap();
        assert!(said.contains("zenity is not installed"), "{said}");
        assert!(said.contains("type the path in the field"), "{said}");
        assert!(said.contains("xdg-desktop-portal-gtk"), "{said}");
        assert!(
            no_dialog_reason(Duration::from_millis(30), true)
                .unwrap()
                .contains("zenity gave nothing")
        );
        // A person who looked at the dialog and cancelled it gets no message.
        assert_eq!(no_dialog_reason(Duration::from_secs(2), false), None);
    }

    #[test]
    fn a_program_is_found_on_the_path() {
        assert!(on_path("sh") || on_path("bash"));
        assert!(!on_path("no-such-program-roomlayout"));
    }
}
