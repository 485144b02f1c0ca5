//! The window's background threads give way to the UI thread.
//!
//! A run, an export or a texture build can keep every core busy; on a 2-core machine the
//! UI thread then drew frames of 35–60 ms (`cargo bench --bench ui_frames`, 50 views).
//! Every background thread
//! the window starts (the worker, the writer, the builders, the thread pool the stages
//! share) runs at a lower priority, and a replaced run is dropped on a thread of its own.
//! [`spawn`] starts the builders' threads (photos, overlays, point clouds, model checks).

/// How much lower than the thread that starts it a background thread runs (added to a
/// Linux nice value, whose range ends at [`LOWEST_NICE`]).
pub const BACKGROUND_NICE_INCREMENT: i32 = 10;
/// The lowest priority a Linux thread can have (its highest nice value).
pub const LOWEST_NICE: i32 = 19;

/// Lowers the calling thread's priority by [`BACKGROUND_NICE_INCREMENT`] (on Linux, where
/// a nice value is a thread's own; elsewhere it stays as it is). A thread whose priority
/// cannot be lowered works the same, only competing with the UI thread as before.
pub fn lower_this_threads_priority() -> std::io::Result<()> {
    #[cfg(target_os = "linux")]
    {
        // `PRIO_PROCESS` with no pid reads and changes only the calling thread on Linux.
        let now = rustix::process::getpriority_process(None)?;
        rustix::process::setpriority_process(
            None,
            (now + BACKGROUND_NICE_INCREMENT).min(LOWEST_NICE),
        )?;
    }
    Ok(())
}

/// Starts the thread pool the stages share (rayon's global pool), its threads at the
/// background priority; a no-op when the pool already exists (started by an earlier
/// window in the same process, or by a test).
pub fn start_background_pool() {
    let _already_started = rayon::ThreadPoolBuilder::new()
        .thread_name(|i| format!("roomlayout-pool-{i}"))
        .start_handler(|_| give_way())
        .build_global();
}

/// [`lower_this_threads_priority`] for a thread that goes on either way (see there).
pub fn give_way() {
    let _normal_priority_then = lower_this_threads_priority();
}

/// Drops `value` on a thread of its own: a run at 50 views holds hundreds of MB (pairs,
/// pointmaps, the aligned scene), and giving that memory back (`munmap`, tens of ms) in
/// the frame that takes the new run in made that frame slow. Where no thread can be
/// started the value is dropped here, at once: the same outcome, only in this frame.
pub fn drop_off_ui_thread<T: Send + 'static>(value: T) {
    // A failed spawn hands the closure, and with it `value`, back to be dropped here.
    let _dropped_here_instead = std::thread::Builder::new()
        .name("roomlayout-drop".into())
        .spawn(move || {
            give_way();
            drop(value)
        });
}

/// Runs `work` on a thread of its own named `name`; its result comes on the receiver.
/// `None` if no thread could be had (the caller then does the work itself).
pub(crate) fn spawn<T: Send + 'static>(
    name: &str,
    work: impl FnOnce() -> T + Send + 'static,
) -> Option<std::sync::mpsc::Receiver<T>> {
    let (sender, receiver) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name(name.into())
        .spawn(move || {
            give_way();
            let _ = sender.send(work());
        })
        .ok()
        .map(|_| receiver)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On Linux the calling thread's nice value rises by [`BACKGROUND_NICE_INCREMENT`]
    /// (to at most [`LOWEST_NICE`]) and no other thread's changes (the nice value is per
    /// thread there).
    #[cfg(target_os = "linux")]
    #[test]
    fn a_background_thread_is_lowered_and_the_caller_is_not() {
        let before = rustix::process::getpriority_process(None).expect("own priority");
        let lowered = std::thread::spawn(|| {
            lower_this_threads_priority().expect("lowering is always allowed");
            rustix::process::getpriority_process(None).expect("own priority")
        })
        .join()
        .expect("the thread ends");
        assert_eq!(
            lowered,
            (before + BACKGROUND_NICE_INCREMENT).min(LOWEST_NICE)
        );
        assert_eq!(
            rustix::process::getpriority_process(None).expect("own priority"),
            before
        );
    }
}
