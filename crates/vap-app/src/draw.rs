//! Draw mode: a stroke drawn on the canvas (mouse, pen or finger) becomes the demonstration.
//!
//! Every frame in which the pointer moved while down adds a sample at that frame's time (egui's
//! input time). A pause needs no samples of its own: the next sample comes after the time gap
//! at almost the same place, so the encoding sees the pointer rest. Samples sit on a grid
//! chosen so a drawn demonstration travels through a share link bit for bit: times in
//! whole milliseconds since the press (t = ms / 1000), positions rounded to a decimal step of at
//! most a quarter of a screen point (`vap_io::share::round_to_decimal`). The samples are not
//! resampled: the encoding sees the real timing, so a careful and a hasty stroke differ.

use crate::document::DemoData;

/// Fewer samples than this are not a demonstration (a click, a slip).
pub const MIN_SAMPLES: usize = 10;

/// The finest recording step, in screen points.
const STEP_POINTS: f64 = 0.25;

/// A stroke being drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Stroke {
    /// egui time of the press, in seconds.
    start_secs: f64,
    /// Decimal exponent of the position grid (step 10^−p world units).
    exponent: i32,
    /// Milliseconds since the press, strictly increasing.
    ms: Vec<i64>,
    /// World positions (the two shown dims), on the grid.
    positions: Vec<[f64; 2]>,
}

impl Stroke {
    /// Starts a stroke at `pos_world` at time `time_secs`; `points_per_unit` is the canvas scale
    /// (screen points per world unit), which sets the grid.
    pub fn begin(time_secs: f64, pos_world: [f64; 2], points_per_unit: f64) -> Self {
        let exponent = vap_io::share::decimal_exponent_for_step(STEP_POINTS / points_per_unit);
        let mut stroke = Self {
            start_secs: time_secs,
            exponent,
            ms: Vec::new(),
            positions: Vec::new(),
        };
        stroke.ms.push(0);
        stroke.positions.push(stroke.on_grid(pos_world));
        stroke
    }

    fn on_grid(&self, w: [f64; 2]) -> [f64; 2] {
        w.map(|v| vap_io::share::round_to_decimal(v, self.exponent))
    }

    /// Adds a sample at `time_secs` if the pointer moved (on the grid) and at least a
    /// millisecond passed since the last one. Returns whether it did.
    pub fn push(&mut self, time_secs: f64, pos_world: [f64; 2]) -> bool {
        if !(pos_world.iter().all(|v| v.is_finite()) && time_secs.is_finite()) {
            return false;
        }
        let ms = ((time_secs - self.start_secs) * 1000.0).round() as i64;
        let p = self.on_grid(pos_world);
        let (Some(&last_ms), Some(&last_p)) = (self.ms.last(), self.positions.last()) else {
            return false;
        };
        // On the grid, equal means bit-identical.
        let moved = p
            .iter()
            .zip(&last_p)
            .any(|(a, b)| a.to_bits() != b.to_bits());
        if ms <= last_ms || !moved {
            return false;
        }
        self.ms.push(ms);
        self.positions.push(p);
        true
    }

    /// Samples so far.
    pub fn len(&self) -> usize {
        self.ms.len()
    }

    /// Whether there are none (never: a stroke starts with one).
    pub fn is_empty(&self) -> bool {
        self.ms.is_empty()
    }

    /// The positions so far (world units), for drawing the stroke live.
    pub fn positions(&self) -> &[[f64; 2]] {
        &self.positions
    }

    /// Seconds from the press to the last sample.
    pub fn duration_secs(&self) -> f64 {
        self.ms.last().map_or(0.0, |&ms| ms as f64 / 1000.0)
    }

    /// The demonstration, with dims named `dims`; an error message for a stroke of fewer than
    /// [`MIN_SAMPLES`] samples.
    pub fn finish(self, dims: [String; 2]) -> Result<DemoData, String> {
        if self.len() < MIN_SAMPLES {
            return Err(format!(
                "that stroke has {} samples; a demonstration needs at least {MIN_SAMPLES}: press, draw for a second or so, release",
                self.len()
            ));
        }
        let name = format!("drawn stroke, {:.1} s", self.duration_secs());
        Ok(DemoData {
            name,
            dims: dims.into(),
            t: self.ms.iter().map(|&ms| ms as f64 / 1000.0).collect(),
            positions: self.positions.iter().map(|p| p.to_vec()).collect(),
            orientation: None,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::float_cmp)] // samples sit exactly on the grid
    use super::*;

    #[test]
    fn samples_on_a_grid_with_real_time() {
        let mut s = Stroke::begin(10.0, [1.234_567, -2.0], 5.0);
        // 0.25 pt at 5 pt/unit = 0.05 units: step 0.01.
        assert_eq!(s.positions()[0], [1.23, -2.0]);
        assert!(!s.push(10.0004, [3.0, 3.0]), "same millisecond");
        assert!(s.push(10.016, [1.5, -2.0]));
        assert!(!s.push(10.032, [1.501, -2.0]), "not moved on the grid");
        assert!(!s.push(10.500, [1.502, -2.0]), "resting: no sample");
        assert!(s.push(10.570, [1.52, -2.0]), "moved again after a rest");
        assert!(!s.push(f64::NAN, [0.0, 0.0]));
        assert_eq!(s.len(), 3);
        assert_eq!(s.duration_secs(), 0.57);
        let e = s.clone().finish(["x".into(), "y".into()]).unwrap_err();
        assert!(e.contains("3 samples"), "{e}");
        for k in 0..20 {
            s.push(
                10.6 + f64::from(k) * 0.017,
                [f64::from(k), 0.5 * f64::from(k)],
            );
        }
        let demo = s.finish(["x".into(), "y".into()]).unwrap();
        assert_eq!(demo.t.len(), 23);
        assert!(demo.to_demo().is_ok());
        assert!(demo.t.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(demo.t[1], 0.016);
    }
}
