//! Progress of long work on stderr: how many of the steps (encodings, fits, μ) are done.
//!
//! Shown with `--progress`, or when stderr is a terminal (std::io::IsTerminal); never on stdout,
//! which carries only the result. Lines are whole (one write each, so parallel steps do not
//! interleave mid-line) and at least a second apart: with `--progress` the first comes at once
//! and the last says how long it all took; on a terminal alone, nothing is shown for work done
//! within a second.

use std::io::{IsTerminal as _, Write as _};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use clap::Args;

use crate::output::fmt_num;

/// The `--progress` option.
#[derive(Debug, Clone, Copy, Args)]
pub struct ProgressArgs {
    /// Report progress on stderr (also on by default when stderr is a terminal).
    #[arg(long)]
    pub progress: bool,
}

/// Work that shows no sign of life for this long gets a progress line.
const QUIET: Duration = Duration::from_secs(1);

/// Counts the steps of one piece of work and reports them.
#[derive(Debug)]
pub struct Progress {
    /// What is being done, e.g. `compare: encodings`.
    what: String,
    total: usize,
    done: AtomicUsize,
    started: Instant,
    /// Whether progress is shown at all, and whether it was asked for (then from the start).
    shown: bool,
    asked: bool,
    /// When the last line was written; `None` before the first.
    last: Mutex<Option<Instant>>,
}

impl Progress {
    /// Progress of `total` steps of `what`, shown as [`ProgressArgs`] and stderr say.
    pub fn new(what: impl Into<String>, total: usize, args: ProgressArgs) -> Self {
        let asked = args.progress;
        let p = Self {
            what: what.into(),
            total,
            done: AtomicUsize::new(0),
            started: Instant::now(),
            shown: asked || std::io::stderr().is_terminal(),
            asked,
            last: Mutex::new(None),
        };
        if asked {
            p.line(0);
        }
        p
    }

    /// One more step done.
    pub fn step(&self) {
        self.step_by(1);
    }

    /// `steps` more steps done.
    pub fn step_by(&self, steps: usize) {
        if steps == 0 {
            return;
        }
        let done = self.done.fetch_add(steps, Ordering::Relaxed) + steps;
        if !self.shown || done >= self.total {
            return;
        }
        let now = Instant::now();
        let due = match *self
            .last
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
        {
            Some(last) => now.duration_since(last) >= QUIET,
            None => now.duration_since(self.started) >= QUIET,
        };
        if due {
            self.line(done);
        }
    }

    /// All done: a last line where any was shown.
    pub fn finish(&self) {
        let any = self
            .last
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .is_some();
        if self.shown && (any || self.asked) {
            let done = self.done.load(Ordering::Relaxed);
            let secs = self.started.elapsed().as_secs_f64();
            self.write(&format!(
                "{}: {done}/{} done in {} s\n",
                self.what,
                self.total,
                fmt_num(secs)
            ));
        }
    }

    fn line(&self, done: usize) {
        let secs = self.started.elapsed().as_secs_f64();
        self.write(&if done == 0 {
            format!("{}: 0/{}\n", self.what, self.total)
        } else {
            format!("{}: {done}/{} ({secs:.0} s)\n", self.what, self.total)
        });
    }

    fn write(&self, line: &str) {
        let mut last = self
            .last
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        *last = Some(Instant::now());
        // Progress is a courtesy: a closed stderr is not a reason to stop.
        let _ = std::io::stderr().lock().write_all(line.as_bytes());
    }
}
