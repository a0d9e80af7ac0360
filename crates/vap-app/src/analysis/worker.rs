//! The set's optimisation run by the host: natively a slice of each frame
//! ([`step`]); in the browser slices in tasks of their own between frames (`pump`, below).
//! The run itself — slicing, the outcome — is the model's ([`vap_editor::run`]).

pub use vap_editor::run::{Job, Outcome, Slicing};
use vap_editor::set::SetState;

use crate::view::{Intent, Intents};

/// Advances the set's optimisation by one slice sized by the last frame; true while it runs.
pub fn step(set: &mut SetState, out: &mut Intents) -> bool {
    step_with(set, out, None)
}

/// One slice of `slice_ms`, or sized by the last frame (`None`); true while the run goes on.
fn step_with(set: &mut SetState, out: &mut Intents, slice_ms: Option<f64>) -> bool {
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
                out.push(Intent::Info(m));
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

    use vap_editor::derived::now_secs;
    use vap_editor::set::SetState;

    use super::step_with;
    use crate::view::Intents;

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

    /// What the pump works on: the set, where its messages go, and the frame loop to wake.
    pub trait Host {
        /// The set whose run goes on.
        fn set(&mut self) -> &mut SetState;
        /// Applies what the run asked for (its message when it ends).
        fn apply(&mut self, intents: Intents);
        /// Asks for a frame.
        fn repaint(&self);
    }

    /// Lends the host to a closure, if the editor still runs (false if not).
    pub type Access = Box<dyn Fn(&mut dyn FnMut(&mut dyn Host)) -> bool>;

    thread_local! {
        static ACCESS: RefCell<Option<Access>> = const { RefCell::new(None) };
        static PUMPING: Cell<bool> = const { Cell::new(false) };
    }

    /// How the pump reaches the editor (set once the editor has started).
    pub fn set_access(access: Access) {
        ACCESS.with(|a| *a.borrow_mut() = Some(access));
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

    fn with_host<R>(f: impl FnOnce(&mut dyn Host) -> R) -> Option<R> {
        let mut f = Some(f);
        let mut result = None;
        let reached = ACCESS.with(|a| {
            a.borrow().as_ref().is_some_and(|access| {
                access(&mut |host| {
                    if let Some(f) = f.take() {
                        result = Some(f(host));
                    }
                })
            })
        });
        if reached { result } else { None }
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
            let Some(running) = with_host(|host| {
                let set = host.set();
                let slice_ms = set.job.as_ref().map_or(PUMP_SLICE_MS, slice_ms_for);
                let mut out = Intents::default();
                let running = step_with(set, &mut out, Some(slice_ms));
                host.apply(out);
                running
            }) else {
                return;
            };
            since_paint_ms += (now_secs() - t0) * 1000.0;
            let paint_due = since_paint_ms >= (PAINT_SHARE * paint_ms).max(PUMP_PAINT_MS);
            if !running || paint_due {
                with_host(|host| host.repaint());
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
