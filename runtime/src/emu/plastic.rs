//! The bistable plastic synapses of the LTP array with the calcium-gated stop-learning rule
//! (Brader, Senn & Fusi 2007; Mitra, Fusi & Indiveri 2009; `docs/reference/rolls-chip.md` §3.5).
//!
//! Per synapse (post i, pre j) an analog state w ∈ [0, 1]. On every pre-synaptic spike, with the
//! post neuron's membrane current I_mem and calcium Ca at that moment:
//! * UP   (w += Δ+) if I_mem > θ_mem and θ1 < Ca < θ3,
//! * DOWN (w −= Δ−) if I_mem ≤ θ_mem and θ1 < Ca < θ2.
//!
//! Between spikes w drifts at +α above θ_w and −β at or below it, clipped to [0, 1]. The drift
//! never crosses θ_w, so it is integrated lazily and exactly when the synapse is next touched.
//! The read-out is digital: high (weight current I_w,high) if w > θ_w, low (0) otherwise.
//! Freezing learning stops both the jumps and the drift (the state is held as it is).

use snn_rolls::circuit::LearningParams;

/// Per-synapse parameters after mismatch.
#[derive(Clone, Copy, Debug)]
pub struct SynParams {
    /// Bistability threshold.
    pub theta_w: f64,
    /// Drift up (1/s).
    pub alpha: f64,
    /// Drift down (1/s).
    pub beta: f64,
    /// Potentiation jump.
    pub up: f64,
    /// Depression jump.
    pub down: f64,
    /// Weight current when high (A).
    pub i_w_high: f64,
}

impl SynParams {
    /// Apply the six mismatch factors of a synapse to the global parameters.
    pub fn new(l: &LearningParams, f: &[f32; 6]) -> Self {
        let g = |i: usize| f64::from(f[i]);
        SynParams {
            theta_w: l.theta_w * g(0),
            alpha: l.alpha * g(1),
            beta: l.beta * g(2),
            up: l.delta_up * g(3),
            down: l.delta_down * g(4),
            i_w_high: l.i_w_high * g(5),
        }
    }
}

/// State of the 65536 plastic synapses, indexed `post * 256 + pre`.
#[derive(Clone, Debug)]
pub struct PlasticArray {
    w: Vec<f64>,
    t_last: Vec<u64>,
    learning: bool,
}

/// What the rule did on one pre spike.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Update {
    /// Potentiation jump.
    Up,
    /// Depression jump.
    Down,
    /// No jump (outside the windows, or learning frozen).
    None,
}

impl PlasticArray {
    /// All synapses low (w = 0), learning on.
    pub fn new() -> Self {
        PlasticArray {
            w: vec![0.0; snn_rolls::ARRAY_CELLS],
            t_last: vec![0; snn_rolls::ARRAY_CELLS],
            learning: true,
        }
    }

    /// Whether learning is on.
    pub fn learning(&self) -> bool {
        self.learning
    }

    /// Bring synapse `idx` to tick `t` (drift) using its parameters.
    fn drift(&mut self, idx: usize, t: u64, p: &SynParams) {
        let last = self.t_last[idx];
        if t <= last {
            return;
        }
        self.t_last[idx] = t;
        if !self.learning {
            return;
        }
        let dt = (t - last) as f64 * super::neuron::DT;
        let w = self.w[idx];
        self.w[idx] = if w > p.theta_w {
            (w + p.alpha * dt).min(1.0)
        } else {
            (w - p.beta * dt).max(0.0)
        };
    }

    /// Freeze (false) or resume (true) learning at tick `t`; `params(idx)` gives each
    /// synapse's parameters.
    pub fn set_learning(&mut self, on: bool, t: u64, params: impl Fn(usize) -> SynParams) {
        if on == self.learning {
            return;
        }
        for idx in 0..self.w.len() {
            self.drift(idx, t, &params(idx));
        }
        self.learning = on;
        self.t_last.iter_mut().for_each(|x| *x = t);
    }

    /// The weight-state latch write: w = 1 (high) or 0 (low) at tick `t`.
    pub fn write_state(&mut self, idx: usize, high: bool, t: u64) {
        self.w[idx] = if high { 1.0 } else { 0.0 };
        self.t_last[idx] = self.t_last[idx].max(t);
    }

    /// Analog state at tick `t` (debug read-out; does not modify the state).
    pub fn weight(&self, idx: usize, t: u64, p: &SynParams) -> f64 {
        let mut c = PlasticArray {
            w: vec![self.w[idx]],
            t_last: vec![self.t_last[idx]],
            learning: self.learning,
        };
        c.drift(0, t, p);
        c.w[0]
    }

    /// A pre spike at tick `t` on synapse `idx`, post membrane `x` and calcium `ca`.
    /// Returns the update and the weight current the spike carries (after the update).
    pub fn on_pre(
        &mut self,
        idx: usize,
        t: u64,
        x: f64,
        ca: f64,
        windows: (f64, [f64; 3]),
        p: &SynParams,
    ) -> (Update, f64) {
        self.drift(idx, t, p);
        let (theta_mem, [th1, th2, th3]) = windows;
        let mut u = Update::None;
        if self.learning {
            if x > theta_mem && ca > th1 && ca < th3 {
                self.w[idx] = (self.w[idx] + p.up).min(1.0);
                u = Update::Up;
            } else if x <= theta_mem && ca > th1 && ca < th2 {
                self.w[idx] = (self.w[idx] - p.down).max(0.0);
                u = Update::Down;
            }
        }
        let iw = if self.w[idx] > p.theta_w {
            p.i_w_high
        } else {
            0.0
        };
        (u, iw)
    }
}

impl Default for PlasticArray {
    fn default() -> Self {
        Self::new()
    }
}
