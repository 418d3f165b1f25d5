//! The threads behind the main loop: one for static checks, one for
//! verification, and a small pool for requests. Each takes jobs from its own
//! channel and sends what it made back to the main loop as an [`Event`]; none
//! of them sends anything to the client itself, so the main loop alone
//! decides what is stale.
//!
//! - The checker takes the newest text of each document, the newest version
//!   of each winning over the jobs waiting. A lone change is checked at once.
//!   When jobs arrived while it worked, changes are coming in a burst: it then
//!   merges them until none has come for [`QUIET`] (at most [`MAX_WAIT`]). A
//!   burst of changes costs one or two checks (three if the reader stops
//!   for longer than `QUIET` in the middle of it, on a loaded machine).
//! - The verifier takes a job only once the main loop's debounce has passed,
//!   skips jobs whose cancellation flag is set, and hands the flag to the
//!   search, which looks at it every 4096 states.
//! - A request runs on the pool against a snapshot of the last analysis: a
//!   long verification of one document never delays another's hover.

use super::analysis::{self, Analysis, Verified};
use super::line_index::Encoding;
use crossbeam_channel::{Receiver, Sender, unbounded};
use lsp_server::{RequestId, Response};
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// In a burst of changes, how long the checker waits for a newer version of
/// a text before it checks.
pub const QUIET: Duration = Duration::from_millis(5);
/// The longest the checker waits while jobs keep coming.
pub const MAX_WAIT: Duration = Duration::from_millis(25);
/// The request pool's threads.
const REQUEST_THREADS: usize = 2;

/// What a worker sends to the main loop.
pub enum Event {
    /// A static check; `None` if the checker failed on this text (a bug: the
    /// panic's message is on standard error).
    Analyzed {
        uri: String,
        version: i32,
        analysis: Option<Arc<Analysis>>,
    },
    /// A verification; `None` if it was cancelled or failed. `cancel` is
    /// the job's flag, which tells the main loop which job this was.
    Verified {
        uri: String,
        version: i32,
        result: Option<Arc<Verified>>,
        cancel: Arc<AtomicBool>,
    },
    /// A request's answer.
    Answered { id: RequestId, response: Response },
}

/// A static check to run.
pub struct CheckJob {
    pub uri: String,
    pub version: i32,
    pub text: Arc<str>,
    /// The document's last analysis, whose parse the check reuses for the
    /// lines the edit did not touch ([`crate::syntax::reparse`]).
    pub previous: Option<Arc<Analysis>>,
}

/// A verification to run.
pub struct VerifyJob {
    pub uri: String,
    pub analysis: Arc<Analysis>,
    pub cancel: Arc<AtomicBool>,
}

/// A request to answer.
pub struct Task {
    pub id: RequestId,
    pub cancel: Arc<AtomicBool>,
    pub run: Box<dyn FnOnce() -> Response + Send>,
}

/// The worker threads and the channels to them.
pub struct Workers {
    pub check: Sender<CheckJob>,
    pub verify: Sender<VerifyJob>,
    pub tasks: Sender<Task>,
    threads: Vec<JoinHandle<()>>,
}

impl Workers {
    pub fn start(encoding: Encoding, events: Sender<Event>) -> Workers {
        let (check, check_rx) = unbounded::<CheckJob>();
        let (verify, verify_rx) = unbounded::<VerifyJob>();
        let (tasks, tasks_rx) = unbounded::<Task>();
        let mut threads = Vec::new();
        let to_main = events.clone();
        threads.extend(spawn("torpl-lsp-check", move || {
            checker(&check_rx, encoding, &to_main)
        }));
        let to_main = events.clone();
        threads.extend(spawn("torpl-lsp-verify", move || {
            verifier(&verify_rx, &to_main)
        }));
        for _ in 0..REQUEST_THREADS {
            let (rx, to_main) = (tasks_rx.clone(), events.clone());
            threads.extend(spawn("torpl-lsp-request", move || requests(&rx, &to_main)));
        }
        Workers {
            check,
            verify,
            tasks,
            threads,
        }
    }

    /// Closes the channels and waits for the threads (a running verification
    /// must have been cancelled first).
    pub fn join(self) {
        drop((self.check, self.verify, self.tasks));
        for t in self.threads {
            let _ = t.join();
        }
    }
}

fn spawn(name: &str, f: impl FnOnce() + Send + 'static) -> Option<JoinHandle<()>> {
    // Checks and requests walk syntax trees and expand macro chains: the
    // default 2 MiB overflowed on a valid chain of 10,000 macros.
    let builder = std::thread::Builder::new()
        .name(name.to_string())
        .stack_size(crate::syntax::DEEP_STACK_BYTES);
    match builder.spawn(f) {
        Ok(t) => Some(t),
        Err(e) => {
            eprintln!("torpl lsp: cannot start the thread {name}: {e}");
            None
        }
    }
}

/// Runs `f`, turning a panic into `None` (its message is printed by the
/// panic hook): a bug in a checker must not end the editor's session.
fn guarded<T>(what: &str, f: impl FnOnce() -> T) -> Option<T> {
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    if r.is_err() {
        eprintln!("torpl lsp: {what} failed");
    }
    r.ok()
}

fn checker(jobs: &Receiver<CheckJob>, encoding: Encoding, events: &Sender<Event>) {
    // Whether jobs were waiting when the last checks ended: a burst.
    let mut burst = false;
    while let Ok(first) = jobs.recv() {
        let mut newest: HashMap<String, CheckJob> = HashMap::new();
        let started = Instant::now();
        let mut next = Some(first);
        while let Some(job) = next {
            match newest.get(&job.uri) {
                Some(old) if old.version > job.version => {}
                _ => {
                    newest.insert(job.uri.clone(), job);
                }
            }
            next = if burst {
                let left = MAX_WAIT.saturating_sub(started.elapsed());
                // A timeout or a closed channel: check what there is.
                jobs.recv_timeout(QUIET.min(left)).ok()
            } else {
                jobs.try_recv().ok()
            };
        }
        for (uri, job) in newest {
            let analysis = guarded(&format!("checking {uri}"), || {
                analysis::analyze(
                    &uri,
                    job.version,
                    &job.text,
                    encoding,
                    job.previous.as_deref(),
                )
            });
            let event = Event::Analyzed {
                uri,
                version: job.version,
                analysis: analysis.map(Arc::new),
            };
            if events.send(event).is_err() {
                return;
            }
        }
        burst = !jobs.is_empty();
    }
}

fn verifier(jobs: &Receiver<VerifyJob>, events: &Sender<Event>) {
    while let Ok(first) = jobs.recv() {
        // The newest job of each document; older ones are stale.
        let mut queue = vec![first];
        queue.extend(jobs.try_iter());
        let mut newest: Vec<VerifyJob> = Vec::new();
        for job in queue {
            newest.retain(|j| j.uri != job.uri);
            newest.push(job);
        }
        for job in newest {
            let version = job.analysis.version;
            let result = if job.cancel.load(Ordering::Relaxed) {
                None
            } else {
                guarded(&format!("verifying {}", job.uri), || {
                    analysis::verify(&job.uri, &job.analysis, &job.cancel)
                })
                .flatten()
                .map(Arc::new)
            };
            let event = Event::Verified {
                uri: job.uri,
                version,
                result,
                cancel: job.cancel,
            };
            if events.send(event).is_err() {
                return;
            }
        }
    }
}

fn requests(tasks: &Receiver<Task>, events: &Sender<Event>) {
    for task in tasks {
        // Cancelled while queued: the main loop has answered it already.
        if task.cancel.load(Ordering::Relaxed) {
            continue;
        }
        let id = task.id.clone();
        let response = guarded("a request", task.run).unwrap_or_else(|| {
            Response::new_err(
                id.clone(),
                lsp_server::ErrorCode::InternalError as i32,
                "torpl lsp failed on this request (a bug; see its standard error)".to_string(),
            )
        });
        if events.send(Event::Answered { id, response }).is_err() {
            return;
        }
    }
}
