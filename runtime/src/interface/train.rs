//! A regular spike train with a continuous phase: what the sensor and command encoders emit.

/// A regular spike train with a continuous phase.
#[derive(Clone, Debug)]
pub(super) struct RegularTrain {
    period_us: f64,
    next_us: Option<f64>,
}

impl RegularTrain {
    pub(super) fn new(rate_hz: f64) -> Self {
        RegularTrain {
            period_us: 1e6 / rate_hz,
            next_us: None,
        }
    }

    /// Calls `f(t)` for every spike in `[from, to)`; `on = false` silences (and forgets the phase).
    pub(super) fn emit(&mut self, from: u64, to: u64, on: bool, mut f: impl FnMut(u64)) {
        if !on {
            self.next_us = None;
            return;
        }
        let mut t = self.next_us.unwrap_or(from as f64).max(from as f64);
        while t < to as f64 {
            f(t.round() as u64);
            t += self.period_us;
        }
        self.next_us = Some(t);
    }
}
