//! The multi-demo optimisation, time-sliced: L-BFGS runs for one slice at a time
//! ([`OptimizeRun::advance`] with a progress callback that breaks when the slice is used up)
//! and the next slice goes on where it stopped. Natively each frame runs a slice; in the
//! browser the host runs slices in tasks between frames (vap-app's `analysis::worker::pump`).
//!
//! A frame's slice takes as long as the rest of the last frame took (drawing, presenting, the
//! browser's own work) times [`SLICE_SHARE`], between [`SLICE_MS`] and [`MAX_SLICE_MS`]: on a
//! fast display the run takes about half of each frame, on a slow one (a software renderer at
//! 6 frames a second) the slices grow so that the run still gets about half the wall time,
//! and the UI answers within [`MAX_SLICE_MS`]. The first slice, run when the run starts, takes
//! up to [`FIRST_SLICE_MS`]: a run that short is over before the next frame. A slice whose
//! run would end within half a slice more finishes it (no trailing sliver a frame later).
//!
//! Why slices and not a thread: wasm32 has no threads without cross-origin isolation and a
//! second wasm instance, and a slice of the frame function runs the same code natively, in the
//! browser and in the headless tests. L-BFGS keeps its curvature memory across slices, so a
//! sliced run takes exactly the steps of [`vap_core::optimize::optimize`], however it is cut.

use std::ops::ControlFlow;

use nalgebra::DMatrix;
use vap_core::Real;
use vap_core::optimize::{OptimizeRun, Optimized, SetProblem, Terms};

use crate::derived::now_secs;

/// The shortest slice, ms (leaves room in a 60 Hz frame for drawing).
pub const SLICE_MS: f64 = 8.0;
/// The longest slice while the UI is drawing frames, ms.
pub const MAX_SLICE_MS: f64 = 150.0;
/// The longest first slice, ms: it runs on the click that starts the run, once.
pub const FIRST_SLICE_MS: f64 = 250.0;
/// A slice lasts this many times the rest of the last frame.
pub const SLICE_SHARE: f64 = 1.25;

/// How a run is sliced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slicing {
    /// The shortest slice in milliseconds (∞: the whole run in one frame).
    pub slice_ms: f64,
    /// At most this many iterations per slice (for deterministic tests), if set.
    pub iterations_per_slice: Option<usize>,
}

impl Default for Slicing {
    fn default() -> Self {
        Self {
            slice_ms: SLICE_MS,
            iterations_per_slice: None,
        }
    }
}

/// A run in progress.
#[derive(Debug, Clone)]
pub struct Job {
    /// The iteration budget of the whole run.
    pub budget: usize,
    /// Slices run so far.
    pub slices: usize,
    /// The best points so far (d × (n+1)).
    pub best: DMatrix<Real>,
    /// The objective at the best points.
    pub objective: Real,
    /// When the run started (s, [`now_secs`]).
    pub started_secs: f64,
    /// Wall time spent in slices, ms.
    pub busy_ms: f64,
    /// How it is sliced.
    pub slicing: Slicing,
    run: OptimizeRun,
    /// The result at the end of the last slice.
    last: Option<Optimized>,
    /// When the last slice ended (s, [`now_secs`]).
    last_end_secs: Option<f64>,
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The result (the optimum, or the best points when cancelled).
    pub optimized: Optimized,
    /// Terms at the start of the run.
    pub start: Terms,
    /// Iterations over all slices.
    pub iterations: usize,
    /// Slices it took (a frame's or, in the browser, a task's each).
    pub slices: usize,
    /// Wall time from start to end, ms (frames included).
    pub wall_ms: f64,
    /// Time spent optimising, ms.
    pub busy_ms: f64,
    /// The user cancelled it.
    pub cancelled: bool,
    /// Why the optimiser stopped.
    pub stop: String,
}

impl Job {
    /// A run of `problem` (its options hold the iteration budget) from its start.
    pub fn new(problem: &SetProblem, slicing: Slicing) -> Result<Self, String> {
        let start = problem.start();
        let run = problem.start_run(&start).map_err(|e| e.to_string())?;
        Ok(Self {
            budget: problem.max_iterations(),
            slices: 0,
            best: start,
            objective: run.start().objective,
            started_secs: now_secs(),
            busy_ms: 0.0,
            slicing,
            run,
            last: None,
            last_end_secs: None,
        })
    }

    /// Iterations done so far.
    pub fn done(&self) -> usize {
        self.run.iterations()
    }

    /// Runs one slice (at least one iteration, unless the run ends first) as long as the rest of
    /// the last frame took times [`SLICE_SHARE`]. `Ok(true)` when the run is over.
    pub fn run_slice(&mut self, problem: &SetProblem) -> Result<bool, String> {
        let slice_ms = match self.last_end_secs {
            Some(end) => ((now_secs() - end) * 1000.0 * SLICE_SHARE)
                .min(MAX_SLICE_MS)
                .max(self.slicing.slice_ms),
            // The first slice runs on the click (or the API call) that started the run: a short
            // run ends there.
            None => FIRST_SLICE_MS.max(self.slicing.slice_ms),
        };
        self.run_slice_ms(problem, slice_ms)
    }

    /// Runs one slice of about `slice_ms` (at least one iteration, unless the run ends first).
    /// `Ok(true)` when the run is over.
    pub fn run_slice_ms(&mut self, problem: &SetProblem, slice_ms: f64) -> Result<bool, String> {
        let t0 = now_secs();
        let begun = self.run.iterations();
        let (slicing, budget) = (self.slicing, self.budget);
        let finished = self.run.advance(problem, |p| {
            let in_slice = p.iteration.saturating_sub(begun);
            // The last iteration ends the run in this slice rather than in an empty next one.
            if in_slice == 0 || p.iteration >= budget {
                return ControlFlow::Continue(());
            }
            let elapsed_ms = (now_secs() - t0) * 1000.0;
            let slice_full = slicing.iterations_per_slice.is_some_and(|k| in_slice >= k);
            // A rest that fits in half a slice more is finished now rather than a frame later.
            let rest_ms = (budget - p.iteration) as f64 * elapsed_ms / in_slice as f64;
            let finishes = elapsed_ms + rest_ms <= 1.5 * slice_ms;
            if slice_full || (elapsed_ms >= slice_ms && !finishes) {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        });
        let out = self.run.result(problem).map_err(|e| e.to_string())?;
        let end = now_secs();
        self.busy_ms += (end - t0) * 1000.0;
        self.last_end_secs = Some(end);
        self.slices += 1;
        self.best = out.encoding.points().clone();
        self.objective = out.terms.objective;
        self.last = Some(out);
        Ok(finished)
    }

    /// The outcome so far (`None` before the first slice).
    pub fn outcome(&self, cancelled: bool) -> Option<Outcome> {
        let optimized = self.last.clone()?;
        let stop = if cancelled {
            "cancelled".to_string()
        } else {
            optimized.stop.name().to_string()
        };
        Some(Outcome {
            start: optimized.start,
            iterations: optimized.iterations,
            optimized,
            slices: self.slices,
            wall_ms: (now_secs() - self.started_secs) * 1000.0,
            busy_ms: self.busy_ms,
            cancelled,
            stop,
        })
    }
}
