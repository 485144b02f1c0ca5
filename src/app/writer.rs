//! Background writes: exports, saved sessions and the autosave run on one named thread,
//! in the order they were asked for, so the UI thread never waits on a disk. The window
//! polls the results each frame and shows a spinner while one is pending.

use std::sync::mpsc::{Receiver, Sender, channel};

use super::worker::Wake;

/// What a write was for (the status bar names it while pending).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WriteKind {
    /// The layout export.
    Export,
    /// A session saved by hand.
    Session,
    /// The session autosaved after an edit.
    Autosave,
}

impl WriteKind {
    /// What the status bar says while it is pending.
    pub fn pending_text(self) -> &'static str {
        match self {
            WriteKind::Export => "exporting…",
            WriteKind::Session => "saving the session…",
            WriteKind::Autosave => "autosaving…",
        }
    }
}

/// A write: returns the status line on success, the error otherwise.
type WriteWork = Box<dyn FnOnce() -> Result<String, String> + Send>;

/// A finished write.
pub struct WriteDone {
    /// What it was for.
    pub kind: WriteKind,
    /// The status line, or the error naming the file.
    pub result: Result<String, String>,
}

/// The writer thread, its queue and what is pending.
pub struct Writer {
    jobs: Sender<(WriteKind, WriteWork)>,
    done: Receiver<WriteDone>,
    pending: Vec<WriteKind>,
}

impl Writer {
    /// Starts the thread `roomlayout-writer`; `wake` is called after each write.
    pub fn start(wake: Wake) -> std::io::Result<Self> {
        let (jobs, queue) = channel::<(WriteKind, WriteWork)>();
        let (finished, done) = channel();
        std::thread::Builder::new()
            .name("roomlayout-writer".into())
            .spawn(move || {
                super::background::give_way();
                while let Ok((kind, work)) = queue.recv() {
                    let result = work();
                    if finished.send(WriteDone { kind, result }).is_err() {
                        break;
                    }
                    wake();
                }
            })?;
        Ok(Writer {
            jobs,
            done,
            pending: Vec::new(),
        })
    }

    /// Queues a write.
    pub fn submit(
        &mut self,
        kind: WriteKind,
        work: impl FnOnce() -> Result<String, String> + Send + 'static,
    ) -> Result<(), String> {
        self.jobs
            .send((kind, Box::new(work)))
            .map_err(|_| "the writer thread has stopped".to_string())?;
        self.pending.push(kind);
        Ok(())
    }

    /// The writes finished since the last call (never blocks).
    pub fn poll(&mut self) -> Vec<WriteDone> {
        let finished: Vec<WriteDone> = self.done.try_iter().collect();
        for done in &finished {
            self.no_longer_pending(done.kind);
        }
        finished
    }

    /// Takes one write of `kind` off the pending list.
    fn no_longer_pending(&mut self, kind: WriteKind) {
        if let Some(at) = self.pending.iter().position(|k| *k == kind) {
            self.pending.remove(at);
        }
    }

    /// The oldest write still pending.
    pub fn pending(&self) -> Option<WriteKind> {
        self.pending.first().copied()
    }

    /// Waits until every queued write has finished (at most `timeout`), returning them;
    /// for closing the window and for tests.
    pub fn flush(&mut self, timeout: std::time::Duration) -> Vec<WriteDone> {
        let deadline = std::time::Instant::now() + timeout;
        let mut finished = Vec::new();
        while !self.pending.is_empty() {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            match self.done.recv_timeout(left) {
                Ok(done) => {
                    self.no_longer_pending(done.kind);
                    finished.push(done);
                }
                Err(_) => break,
            }
        }
        finished
    }
}
