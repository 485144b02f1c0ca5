//! Cancel reaches every stage (issue 15, item 4): a fake slow stage run by the window's
//! worker acknowledges Cancel in under 100 ms, and the real stages that used to run to
//! their end (the demo room's generation, the oracle's rendering) stop early.
#![cfg(feature = "gui")]
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)] // test code may fail loudly

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use roomlayout::app::worker::{Event, Job, Worker};

/// Waits for the end of job `job` (done, opened, finished or failed): its message when it
/// failed, and when it ended.
fn wait_end(worker: &Worker, job: u64, timeout: Duration) -> (Option<String>, Instant) {
    let deadline = Instant::now() + timeout;
    while Instant::now() < deadline {
        match worker.poll() {
            Some(Event::Failed { job: j, message }) if j == job => {
                return (Some(message), Instant::now());
            }
            Some(Event::Done { job: j }) | Some(Event::Finished { job: j, .. }) if j == job => {
                return (None, Instant::now());
            }
            Some(Event::Opened { job: j, .. }) if j == job => return (None, Instant::now()),
            _ => std::thread::sleep(Duration::from_micros(200)),
        }
    }
    panic!("job {job} did not end in {timeout:?}");
}

/// A stage doing 30 s of work in 1 ms steps, checking the flag between steps as the real
/// stages do between rows, views and pairs, stops within 100 ms of Cancel.
#[test]
fn a_fake_slow_stage_acknowledges_cancel_within_100_ms() {
    let mut worker = Worker::start(Arc::new(|| {})).unwrap();
    let started = Arc::new(AtomicBool::new(false));
    let flag = started.clone();
    let job = worker
        .submit(Job::Task(Box::new(move |cancel: &AtomicBool| {
            flag.store(true, Ordering::SeqCst);
            let end = Instant::now() + Duration::from_secs(30);
            while Instant::now() < end {
                if cancel.load(Ordering::Relaxed) {
                    return Err("cancelled".into());
                }
                std::thread::sleep(Duration::from_millis(1));
            }
            Ok(())
        })))
        .unwrap();
    while !started.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(1));
    }
    std::thread::sleep(Duration::from_millis(50));
    let cancelled_at = Instant::now();
    worker.cancel();
    let (message, ended) = wait_end(&worker, job, Duration::from_secs(40));
    let latency = ended - cancelled_at;
    eprintln!("fake stage: cancel acknowledged in {latency:?}");
    assert_eq!(message.as_deref(), Some("cancelled"));
    assert!(latency < Duration::from_millis(100), "{latency:?}");
}

/// How long a job takes uncancelled, and how long after Cancel it stops when cancelled
/// `after(uncancelled time)` from its start.
fn cancel_latency(
    job: impl Fn() -> Job,
    after: impl Fn(Duration) -> Duration,
) -> (Duration, Duration, String) {
    let mut worker = Worker::start(Arc::new(|| {})).unwrap();
    let start = Instant::now();
    let number = worker.submit(job()).unwrap();
    let (message, end) = wait_end(&worker, number, Duration::from_secs(600));
    assert!(message.is_none(), "{message:?}");
    let full = end - start;
    let number = worker.submit(job()).unwrap();
    std::thread::sleep(after(full));
    let cancelled_at = Instant::now();
    worker.cancel();
    let (message, end) = wait_end(&worker, number, Duration::from_secs(600));
    (full, end - cancelled_at, message.unwrap_or_default())
}

/// Generating the demo room stops between its views: cancelled a fifth of the way in (of
/// the time it takes uncancelled: a fixed delay outlived the whole generation on a fast
/// run), it fails as cancelled well before it would have ended.
#[test]
fn the_demo_generation_stops_between_views() {
    let (full, latency, message) = cancel_latency(|| Job::Demo, |full| full / 5);
    eprintln!("demo room: {full:?} in all, cancel acknowledged in {latency:?}");
    assert!(message.contains("cancelled"), "{message}");
    assert!(latency < full / 2, "{latency:?} of {full:?}");
}

/// The oracle's pipeline run stops within a row of its rendering and between pairs.
#[test]
fn an_oracle_run_stops_early() {
    let loaded = roomlayout::app::worker::demo(&AtomicBool::new(false)).unwrap();
    let (full, latency, message) = cancel_latency(
        || Job::Run {
            loaded: loaded.clone(),
            options: Default::default(),
        },
        |_| Duration::from_millis(100),
    );
    eprintln!("oracle run: {full:?} in all, cancel acknowledged in {latency:?}");
    assert!(message.contains("cancelled"), "{message}");
    assert!(latency < full / 4, "{latency:?} of {full:?}");
}
