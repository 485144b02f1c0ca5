//! The pipeline's worker: one named thread that opens inputs and runs the pipeline,
//! talking to the window over bounded channels. The window never waits on it: it polls
//! events each frame, and the worker asks egui for a repaint whenever it sends one.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex};

use super::state::Loaded;
use crate::io::input::{InputKind, InputSource, classify, open_as_cancellable};
use crate::io::session::{SessionFile, SessionInput, read_session};
use crate::model::RunOptions;
use crate::pipeline::{Observer, Partial, RunOutput, Stage, run_input};

/// A job for the worker.
pub enum Job {
    /// Open a path (any input kind, or a session).
    Open(PathBuf),
    /// Open photo files as one room, in this order.
    OpenPhotos(Vec<PathBuf>),
    /// Generate the built-in demo room.
    Demo,
    /// Run the pipeline on an opened input.
    Run {
        /// The input.
        loaded: Loaded,
        /// The run's settings (backend, detector, thresholds).
        options: RunOptions,
    },
    /// Any other cancellable work (a test's fake slow stage, say): it is handed the job's
    /// cancel flag and answers [`Event::Done`] or [`Event::Failed`].
    Task(Task),
}

/// Cancellable work for [`Job::Task`]: handed the job's cancel flag.
pub type Task = Box<dyn FnOnce(&AtomicBool) -> Result<(), String> + Send>;

/// What the worker reports; `job` is the number [`Worker::submit`] returned.
pub enum Event {
    /// An input was opened.
    Opened {
        /// Job number.
        job: u64,
        /// The input.
        loaded: Loaded,
        /// The session it came from, if it was one.
        session: Option<Box<SessionFile>>,
    },
    /// A stage advanced.
    Progress {
        /// Job number.
        job: u64,
        /// The stage reporting (detect, pointmaps, align, planes, merge, assemble).
        stage: Stage,
        /// 0..1.
        fraction: f64,
    },
    /// A stage finished with this output.
    Partial {
        /// Job number.
        job: u64,
        /// What the stage gave (detections, the aligned scene, g1's views, g2's clusters).
        partial: Partial,
    },
    /// A line for the person watching (the pair graph, photos that resemble no other).
    Notice {
        /// Job number.
        job: u64,
        /// The line.
        line: String,
    },
    /// The run finished.
    Finished {
        /// Job number.
        job: u64,
        /// The whole run's output.
        output: Box<RunOutput>,
    },
    /// A [`Job::Task`] finished.
    Done {
        /// Job number.
        job: u64,
    },
    /// The job failed (or was cancelled); the message names the file or stage.
    Failed {
        /// Job number.
        job: u64,
        /// What went wrong.
        message: String,
    },
}

/// The worker thread and its channels.
pub struct Worker {
    jobs: SyncSender<(u64, Job, Arc<AtomicBool>)>,
    events: Receiver<Event>,
    cancel: Arc<AtomicBool>,
    next_job: u64,
}

/// Called after every event is sent (egui's `request_repaint`).
pub type Wake = Arc<dyn Fn() + Send + Sync>;

/// Opens `path` as an input (or a session holding one), stopping between files once
/// `cancel` is set.
pub fn open(path: &Path, cancel: &AtomicBool) -> Result<(Loaded, Option<SessionFile>), String> {
    let path = std::fs::canonicalize(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let kind = classify(&path).map_err(|e| e.to_string())?;
    let input = SessionInput::Path { path: path.clone() };
    match kind {
        InputKind::Session => {
            let session = read_session(&path).map_err(|e| e.to_string())?;
            let loaded = match &session.input {
                SessionInput::Demo => demo(cancel)?,
                SessionInput::Photos { paths } => open_photos(paths, cancel)
                    .map_err(|e| format!("{e} (input of session {})", path.display()))?,
                SessionInput::Path { path: input } => {
                    if crate::io::session::is_session_path(input) {
                        return Err(format!(
                            "{}: the session's input is another session",
                            path.display()
                        ));
                    }
                    open(input, cancel)
                        .map_err(|e| format!("{} (input of session {})", e, path.display()))?
                        .0
                }
            };
            Ok((loaded, Some(session)))
        }
        _ => {
            let opened = open_as_cancellable(&path, kind, cancel).map_err(|e| e.to_string())?;
            Ok((
                Loaded {
                    input,
                    room: Arc::new(opened.room),
                    source: Arc::new(opened.source),
                },
                None,
            ))
        }
    }
}

/// Opens photo files as one room in the order given ([`read_photo_files`]), stopping
/// between photos once `cancel` is set.
///
/// [`read_photo_files`]: crate::io::input::read_photo_files
pub fn open_photos(paths: &[PathBuf], cancel: &AtomicBool) -> Result<Loaded, String> {
    let paths = paths
        .iter()
        .map(|p| std::fs::canonicalize(p).map_err(|e| format!("{}: {e}", p.display())))
        .collect::<Result<Vec<_>, String>>()?;
    let room = crate::io::input::read_photo_files(&paths, cancel).map_err(|e| e.to_string())?;
    Ok(Loaded {
        input: SessionInput::Photos { paths },
        room: Arc::new(room),
        source: Arc::new(InputSource::Photos),
    })
}

/// The built-in demo room, stopping between views once `cancel` is set.
pub fn demo(cancel: &AtomicBool) -> Result<Loaded, String> {
    let room =
        crate::synth::demo_room_cancellable(cancel).map_err(|e| format!("demo room: {e}"))?;
    Ok(Loaded {
        input: SessionInput::Demo,
        room: Arc::new(room),
        source: Arc::new(InputSource::Photos),
    })
}

/// Runs the pipeline on `loaded` (its pair predictions when it is a `pairs.npz`).
pub fn run(
    loaded: &Loaded,
    options: &RunOptions,
    observer: &Observer,
    cancel: &AtomicBool,
) -> Result<RunOutput, String> {
    run_input(&loaded.room, &loaded.source, options, observer, cancel)
        .map_err(|e| format!("{}: {e}", loaded.room.name))
}

/// [`run`] reporting to the window: progress with `try_send` (dropped when the window
/// lags, never waited on), stage outputs in order.
fn run_reporting(
    loaded: &Loaded,
    options: &RunOptions,
    job: u64,
    events: &SyncSender<Event>,
    wake: &Wake,
    cancel: &AtomicBool,
) -> Result<RunOutput, String> {
    let progress = |stage: Stage, fraction: f64| {
        if !matches!(
            events.try_send(Event::Progress {
                job,
                stage,
                fraction
            }),
            Err(TrySendError::Disconnected(_))
        ) {
            wake();
        }
    };
    let sink = Mutex::new(());
    let partial = |partial: Partial| {
        let _order = sink.lock();
        if events.send(Event::Partial { job, partial }).is_ok() {
            wake();
        }
    };
    let notice = |line: String| {
        let _order = sink.lock();
        if events.send(Event::Notice { job, line }).is_ok() {
            wake();
        }
    };
    let observer = Observer {
        progress: &progress,
        partial: Some(&partial),
        notice: Some(&notice),
    };
    run(loaded, options, &observer, cancel)
}

impl Worker {
    /// Starts the thread `roomlayout-worker`.
    pub fn start(wake: Wake) -> std::io::Result<Self> {
        let (jobs, job_queue) = sync_channel::<(u64, Job, Arc<AtomicBool>)>(4);
        let (event_sender, events) = sync_channel::<Event>(64);
        // The thread is not joined: it ends when the job sender drops, and closing the
        // window never waits for a long stage.
        std::thread::Builder::new()
            .name("roomlayout-worker".into())
            .spawn(move || {
                super::background::give_way();
                while let Ok((job, work, cancel)) = job_queue.recv() {
                    let event = match work {
                        Job::Task(work) => match work(&cancel) {
                            Ok(()) => Event::Done { job },
                            Err(message) => Event::Failed { job, message },
                        },
                        Job::Open(path) => match open(&path, &cancel) {
                            Ok((loaded, session)) => Event::Opened {
                                job,
                                loaded,
                                session: session.map(Box::new),
                            },
                            Err(message) => Event::Failed { job, message },
                        },
                        Job::OpenPhotos(paths) => match open_photos(&paths, &cancel) {
                            Ok(loaded) => Event::Opened {
                                job,
                                loaded,
                                session: None,
                            },
                            Err(message) => Event::Failed { job, message },
                        },
                        Job::Demo => match demo(&cancel) {
                            Ok(loaded) => Event::Opened {
                                job,
                                loaded,
                                session: None,
                            },
                            Err(message) => Event::Failed { job, message },
                        },
                        Job::Run { loaded, options } => {
                            match run_reporting(
                                &loaded,
                                &options,
                                job,
                                &event_sender,
                                &wake,
                                &cancel,
                            ) {
                                Ok(output) => Event::Finished {
                                    job,
                                    output: Box::new(output),
                                },
                                Err(message) => Event::Failed { job, message },
                            }
                        }
                    };
                    if event_sender.send(event).is_err() {
                        break;
                    }
                    wake();
                }
            })?;
        Ok(Worker {
            jobs,
            events,
            cancel: Arc::new(AtomicBool::new(false)),
            next_job: 1,
        })
    }

    /// Queues a job, cancelling the one in flight; returns its number.
    pub fn submit(&mut self, job: Job) -> Result<u64, String> {
        self.cancel.store(true, Ordering::Relaxed);
        self.cancel = Arc::new(AtomicBool::new(false));
        let number = self.next_job;
        self.next_job += 1;
        self.jobs
            .try_send((number, job, self.cancel.clone()))
            .map_err(|e| match e {
                TrySendError::Full(_) => "the worker is busy; try again in a moment".to_string(),
                TrySendError::Disconnected(_) => "the worker thread has stopped".to_string(),
            })?;
        Ok(number)
    }

    /// Asks the job in flight to stop (it stops at its next check).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// The next event, if any (never blocks).
    pub fn poll(&self) -> Option<Event> {
        self.events.try_recv().ok()
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        // Stop the job in flight; the job sender drops next, which ends the thread.
        self.cancel.store(true, Ordering::Relaxed);
    }
}
