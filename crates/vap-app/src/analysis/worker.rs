//! The multi-demo optimisation, time-sliced: L-BFGS runs for one slice at a time
//! ([`OptimizeRun::advance`] with a progress callback that breaks when the slice is used up)
//! and the next slice goes on where it stopped. Natively each frame runs a slice; in the
//! browser slices run in tasks between frames (`pump`, below).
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

use crate::app::VapApp;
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

/// Advances the set's optimisation by one slice sized by the last frame; true while it runs.
pub fn step(app: &mut VapApp) -> bool {
    step_with(app, None)
}

/// One slice of `slice_ms`, or sized by the last frame (`None`); true while the run goes on.
fn step_with(app: &mut VapApp, slice_ms: Option<f64>) -> bool {
    let set = &mut app.analysis.set;
    let (Some(job), Some(prepared)) = (set.job.as_mut(), set.prepared.as_ref()) else {
        return false;
    };
    let slice = match slice_ms {
        Some(ms) => job.run_slice_ms(&prepared.problem, ms),
        None => job.run_slice(&prepared.problem),
    };
    match slice {
        Ok(false) => true,
        Ok(true) => {
            set.outcome = job.outcome(false);
            set.job = None;
            let message = set.outcome.as_ref().map(|o| {
                format!(
                    "The set's optimisation finished: {} iterations ({}). The result is in the Demonstration set window.",
                    o.iterations, o.stop
                )
            });
            if let Some(m) = message {
                app.set_info(m);
            }
            false
        }
        Err(e) => {
            set.error = Some(e);
            set.job = None;
            false
        }
    }
}

/// In the browser the run goes on between frames, in tasks of its own: a frame drawn by a
/// software renderer can take longer than any slice the UI can afford, so slices tied to frames
/// would leave the run most of the wall time idle. Each task runs a slice of [`PUMP_SLICE_MS`]
/// (longer while the run has waited more than it computed) and yields to the page (input,
/// other tasks); a repaint is asked for only once the run has
/// computed [`PAINT_SHARE`] times as long as the last repaint took (and at least
/// [`PUMP_PAINT_MS`]), so drawing never takes more than about a third of the wall time and the
/// progress on screen stays current.
#[cfg(target_arch = "wasm32")]
pub mod pump {
    use std::cell::{Cell, RefCell};

    use wasm_bindgen::JsValue;

    use super::step_with;
    use crate::app::VapApp;
    use crate::derived::now_secs;

    /// One task's slice, ms: the longest the page waits for input while a run goes on.
    pub const PUMP_SLICE_MS: f64 = 80.0;
    /// The longest slice, ms, when the run has waited more than it has computed: only where
    /// frames themselves take hundreds of milliseconds (a software renderer on a busy machine)
    /// does a slice grow this long.
    pub const MAX_PUMP_SLICE_MS: f64 = 400.0;
    /// The run aims to have computed this many times as long as it has waited.
    pub const WAIT_SHARE: f64 = 1.3;
    /// The shortest compute between repaints, ms (the progress on screen moves about six times
    /// a second on a fast display).
    pub const PUMP_PAINT_MS: f64 = 150.0;
    /// Compute between repaints, in units of the last repaint's wall time: drawing (with the
    /// extra frame egui may ask for after it) takes at most about a third of the run's wall
    /// time.
    pub const PAINT_SHARE: f64 = 3.0;

    thread_local! {
        static RUNNER: RefCell<Option<eframe::WebRunner>> = const { RefCell::new(None) };
        static PUMPING: Cell<bool> = const { Cell::new(false) };
    }

    /// The runner whose app the pump advances (set once the editor has started).
    pub fn set_runner(runner: eframe::WebRunner) {
        RUNNER.with(|r| *r.borrow_mut() = Some(runner));
    }

    /// Starts the pump unless it runs already; it ends with the run.
    pub fn ensure_running() {
        if PUMPING.with(|p| p.replace(true)) {
            return;
        }
        wasm_bindgen_futures::spawn_local(async {
            run().await;
            PUMPING.with(|p| p.set(false));
        });
    }

    fn with_app<R>(f: impl FnOnce(&mut VapApp) -> R) -> Option<R> {
        let runner = RUNNER.with(|r| r.borrow().clone())?;
        let mut app = runner.app_mut::<VapApp>()?;
        Some(f(&mut app))
    }

    async fn run() {
        let mut since_paint_ms = 0.0;
        let mut paint_ms = 0.0_f64;
        let mut awaiting_paint = false;
        loop {
            let yielded = now_secs();
            next_task().await;
            let gap_ms = (now_secs() - yielded) * 1000.0;
            // The first gap after a repaint request holds the repaint.
            if awaiting_paint {
                paint_ms = gap_ms;
                awaiting_paint = false;
            }
            let t0 = now_secs();
            let Some(running) = with_app(|a| {
                let slice_ms = a
                    .analysis
                    .set
                    .job
                    .as_ref()
                    .map_or(PUMP_SLICE_MS, slice_ms_for);
                step_with(a, Some(slice_ms))
            }) else {
                return;
            };
            since_paint_ms += (now_secs() - t0) * 1000.0;
            let paint_due = since_paint_ms >= (PAINT_SHARE * paint_ms).max(PUMP_PAINT_MS);
            if !running || paint_due {
                with_app(|a| a.request_repaint());
                since_paint_ms = 0.0;
                awaiting_paint = true;
            }
            if !running {
                return;
            }
        }
    }

    /// The next slice: [`PUMP_SLICE_MS`], or longer (up to [`MAX_PUMP_SLICE_MS`]) while the
    /// time the run has waited (frames drawn for any reason, the page's other tasks) exceeds
    /// the time it has computed, so that the run keeps at least about half of its wall time.
    fn slice_ms_for(job: &super::Job) -> f64 {
        let wall_ms = (now_secs() - job.started_secs) * 1000.0;
        let waited_ms = wall_ms - job.busy_ms;
        (WAIT_SHARE * waited_ms - job.busy_ms).clamp(PUMP_SLICE_MS, MAX_PUMP_SLICE_MS)
    }

    /// Resolves in a later task of the page's event loop (a zero-delay timeout).
    async fn next_task() {
        let promise = js_sys::Promise::new(&mut |resolve, _reject| {
            let scheduled = web_sys::window().is_some_and(|w| {
                w.set_timeout_with_callback_and_timeout_and_arguments_0(&resolve, 0)
                    .is_ok()
            });
            if !scheduled {
                let _ = resolve.call0(&JsValue::NULL);
            }
        });
        let _ = wasm_bindgen_futures::JsFuture::from(promise).await;
    }
}
