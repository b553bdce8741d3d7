//! One background job of the app: planning, the route search, the twin's flight and a
//! comparison's plan each run as a [`Job`], the shape of Bevy's `async_compute` example (a value
//! the plugin keeps in a component or resource and polls every frame, taking the answer once it
//! is ready) on a thread of its own rather than on `AsyncComputeTaskPool`: the job lowers its
//! thread's OS priority (nice [`JOB_NICE`]), which would stay on a pool thread after the job.
//! The work's progress comes over a crossbeam channel drained each frame, a cancel flag asks it
//! to stop (the simplex checks it between evaluations), and a panic is caught with its message.

use std::any::Any;
use std::fmt;
use std::panic::AssertUnwindSafe;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use crossbeam_channel::{Receiver, Sender, TryRecvError};

/// A computation on a background thread: its answer once ready, its progress reports of type
/// `P`, and its cancel flag.
pub struct Job<T, P = ()> {
    answer: Receiver<Result<T, Crash>>,
    progress: Receiver<P>,
    cancel: Arc<AtomicBool>,
}

/// What the work of a [`Job`] is given: the cancel flag to check and the channel to report
/// progress on.
pub struct JobContext<P> {
    cancel: Arc<AtomicBool>,
    progress: Sender<P>,
}

impl<P> JobContext<P> {
    /// The flag set when the job is cancelled (the core's `Progress::cancel`).
    pub fn cancel_flag(&self) -> &AtomicBool {
        &self.cancel
    }

    /// Sends one progress report to the app.
    pub fn report(&self, p: P) {
        // The receiver is gone only when the app stopped caring about this job.
        let _ = self.progress.send(p);
    }
}

/// Why a job gave no answer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Crash {
    /// The work panicked, with this message.
    Panicked(String),
    /// The thread ended without an answer (it could not be started).
    NoAnswer,
}

impl fmt::Display for Crash {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Crash::Panicked(msg) => f.write_str(msg),
            Crash::NoAnswer => f.write_str("its thread ended without an answer"),
        }
    }
}

impl<T: Send + 'static, P: Send + 'static> Job<T, P> {
    /// Runs `work` on a new thread named `name`, at nice [`JOB_NICE`]; the error is the OS's when
    /// the thread cannot be started.
    pub fn spawn(name: &str, work: impl FnOnce(&JobContext<P>) -> T + Send + 'static) -> std::io::Result<Self> {
        let (progress_tx, progress) = crossbeam_channel::unbounded();
        let (answer_tx, answer) = crossbeam_channel::bounded(1);
        let cancel = Arc::new(AtomicBool::new(false));
        let context = JobContext {
            cancel: cancel.clone(),
            progress: progress_tx,
        };
        let run = move || {
            lower_thread_priority();
            let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| work(&context)))
                .map_err(|payload| Crash::Panicked(panic_message(payload.as_ref())));
            let _ = answer_tx.send(outcome);
        };
        std::thread::Builder::new().name(name.into()).spawn(run)?;
        Ok(Self {
            answer,
            progress,
            cancel,
        })
    }

    /// A job whose thread never started: its poll says [`Crash::NoAnswer`].
    pub fn abandoned() -> Self {
        let (_, progress) = crossbeam_channel::unbounded();
        let (_, answer) = crossbeam_channel::bounded(1);
        Self {
            answer,
            progress,
            cancel: Arc::new(AtomicBool::new(false)),
        }
    }
}

impl<T, P> Job<T, P> {
    /// The answer if it is ready (the work's value, or why there is none); `None` while running.
    /// An answer is given once.
    pub fn poll(&self) -> Option<Result<T, Crash>> {
        match self.answer.try_recv() {
            Ok(outcome) => Some(outcome),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => Some(Err(Crash::NoAnswer)),
        }
    }

    /// The progress reports that arrived since the last call, in order.
    pub fn progress(&self) -> impl Iterator<Item = P> + '_ {
        self.progress.try_iter()
    }

    /// Asks the work to stop (it answers when it sees the flag).
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whether the job was asked to stop.
    pub fn is_cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }
}

/// The OS priority of a job's thread: nice 10, so the UI thread and a software renderer's
/// threads (llvmpipe renders on the CPU) run first on a machine with few cores. On Linux a nice
/// value belongs to the calling thread (setpriority(2), PRIO_PROCESS with id 0); elsewhere the
/// thread keeps its priority.
pub const JOB_NICE: i32 = 10;

// The one unsafe call of the app (its test reads the value back the same way): a libc function
// with no safe wrapper in our dependencies.
#[allow(unsafe_code)]
fn lower_thread_priority() {
    #[cfg(target_os = "linux")]
    // SAFETY: setpriority only reads its arguments; on failure the thread keeps its priority.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, 0, JOB_NICE);
    }
}

/// The text a panic was raised with (`panic!("…")` gives a `&str` or a `String`).
fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}
