//! The Pushbot plant: the robot turning in place on one driven track (`rolls-chip.md` §5.2).
//!
//! ```text
//! motor:  τ_m dω/dt = G·φ(u(t − L)) − (1 + h(t))·ω        φ(u) = sign(u)·max(|u| − u_dz, 0)
//! yaw:    Ω = r·ω / D                                      (pivot about the idle track)
//! gyro:   y_k = round(k_g·Ω(k·T_s) + b + σ_add·ε_k + c_v·|k_g·Ω|·z_k)    every T_s = 5 ms
//!         z_k = a·z_{k−1} + √(1−a²)·η_k,  a = exp(−T_s/τ_n)    (unit-variance low-passed vibration)
//! ```
//!
//! `u` is the integer command, clipped to ±100, held between commands and seen by the motor `L`
//! after it was sent. `h(t)` is the hold-back load: 0 normally, ramping linearly to `h₀` over
//! `ramp` at the start of a hold and back to 0 at its end. Within one integration step the input
//! is constant, so the motor is advanced with the exact exponential update
//! `ω ← ω∞ + (ω − ω∞)·exp(−(1+h)·Δt/τ_m)`, `ω∞ = G·φ/(1+h)`, and the result does not depend on
//! the step except through the sampling of `h(t)` at step midpoints.
//!
//! The noise is deterministic for a seed (ChaCha8Rng, stream 0 for the gyro). With the defaults the
//! steady reading at u = 30 is 1000 units with std √(20² + (0.0806·1000)²) ≈ 83 units; at the
//! paper's 1012 units the std is 84.0.

mod config;

use std::collections::VecDeque;

use rand::RngExt;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

pub use config::{HoldConfig, HoldKind, PlantConfig, Time, TimeError, TimeRange};

/// One gyro reading in raw units, as the eDVS sends it (`-S7 x y z`); z is the yaw axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GyroSample {
    /// Simulated time of the sample in µs.
    pub t_us: u64,
    /// Raw x, y, z readings.
    pub xyz: [i32; 3],
}

/// A plant configuration that cannot be simulated.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("plant.{field}: {problem}")]
pub struct PlantError {
    /// The offending field (dotted path inside `[plant]`).
    pub field: &'static str,
    /// What is wrong with it.
    pub problem: String,
}

/// The simulated robot: motor, yaw kinematics, gyro and hold-back perturbation.
#[derive(Clone, Debug)]
pub struct Plant {
    cfg: PlantConfig,
    rng: ChaCha8Rng,
    t_us: u64,
    next_sample_us: u64,
    /// Sprocket speed ω in rad/s.
    omega: f64,
    /// The command the motor currently sees.
    u_now: i32,
    /// Sent commands not yet seen by the motor: (time they take effect, command).
    pending: VecDeque<(u64, i32)>,
    /// Hold windows [start, end) in µs.
    holds: Vec<(u64, u64)>,
    /// Vibration noise state (unit variance).
    vib: f64,
    vib_a: f64,
}

impl Plant {
    /// A plant at rest at t = 0 with noise seeded from `seed`.
    pub fn new(cfg: &PlantConfig, seed: u64) -> Result<Plant, PlantError> {
        if let Some((field, problem)) = cfg.problems().into_iter().next() {
            return Err(PlantError { field, problem });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(0);
        let vib_a = if cfg.noise_tau.us() == 0 {
            0.0
        } else {
            (-cfg.sample_period.secs() / cfg.noise_tau.secs()).exp()
        };
        // Start the vibration process in its stationary distribution.
        let vib: f64 = rng.sample(StandardNormal);
        Ok(Plant {
            next_sample_us: cfg.sample_period.us(),
            cfg: cfg.clone(),
            rng,
            t_us: 0,
            omega: 0.0,
            u_now: 0,
            pending: VecDeque::new(),
            holds: Vec::new(),
            vib,
            vib_a,
        })
    }

    /// The configuration this plant runs with.
    pub fn config(&self) -> &PlantConfig {
        &self.cfg
    }

    /// The plant's clock in µs (advanced by [`Plant::advance`]).
    pub fn now_us(&self) -> u64 {
        self.t_us
    }

    /// Sends a speed command at the plant's current time; clipped to ±saturation, it reaches the
    /// motor after the configured latency.
    pub fn command(&mut self, u: i32) {
        let u = u.clamp(-self.cfg.saturation, self.cfg.saturation);
        let t = self.t_us + self.cfg.latency.us();
        self.pending.push_back((t, u));
    }

    /// The command the motor sees now.
    pub fn motor_command(&self) -> i32 {
        self.u_now
    }

    /// Schedules a hold-back from `start_us` for `len_us` (ramps included in the window).
    pub fn add_hold(&mut self, start_us: u64, len_us: u64) {
        self.holds.push((start_us, start_us.saturating_add(len_us)));
    }

    /// The perturbation strength s(t) ∈ [0, 1] (h = s·h₀): 1 while fully held, ramps at the edges.
    pub fn perturbation(&self, t_us: u64) -> f64 {
        let ramp = self.cfg.hold.ramp.us() as f64;
        self.holds
            .iter()
            .map(|&(a, b)| {
                if t_us < a || t_us >= b {
                    0.0
                } else if ramp <= 0.0 {
                    1.0
                } else {
                    let up = (t_us - a) as f64 / ramp;
                    let down = (b - t_us) as f64 / ramp;
                    up.min(down).min(1.0)
                }
            })
            .fold(0.0, f64::max)
    }

    /// The yaw rate Ω in rad/s.
    pub fn yaw_rate(&self) -> f64 {
        self.cfg.wheel_radius * self.omega / self.cfg.track_separation
    }

    /// The noise-free gyro reading k_g·Ω + b in raw units.
    pub fn true_gyro(&self) -> f64 {
        self.cfg.gyro_scale * self.yaw_rate() + self.cfg.gyro_bias
    }

    /// Advances the plant to `until_us` (rounded down to the integration step) and returns the gyro
    /// samples taken on the way, in time order.
    pub fn advance(&mut self, until_us: u64) -> Vec<GyroSample> {
        let dt = self.cfg.step.us();
        let mut out = Vec::new();
        while self.t_us + dt <= until_us {
            while let Some(&(t, u)) = self.pending.front() {
                if t > self.t_us {
                    break;
                }
                self.u_now = u;
                self.pending.pop_front();
            }
            self.step_motor(dt);
            self.t_us += dt;
            if self.t_us >= self.next_sample_us {
                out.push(self.sample());
                self.next_sample_us += self.cfg.sample_period.us();
            }
        }
        out
    }

    fn step_motor(&mut self, dt: u64) {
        let h0 = match self.cfg.hold.kind {
            HoldKind::Stall => self.cfg.hold.stall_drag,
            HoldKind::Drag => self.cfg.hold.drag,
        };
        let h = h0 * self.perturbation(self.t_us + dt / 2);
        let drive = self.cfg.motor_gain * self.cfg.effective_command(self.u_now);
        let w_inf = drive / (1.0 + h);
        let decay = (-(1.0 + h) * dt as f64 * 1e-6 / self.cfg.tau_m.secs()).exp();
        self.omega = w_inf + (self.omega - w_inf) * decay;
    }

    fn sample(&mut self) -> GyroSample {
        let a = self.vib_a;
        let eta: f64 = self.rng.sample(StandardNormal);
        self.vib = a * self.vib + (1.0 - a * a).sqrt() * eta;
        let white: f64 = self.rng.sample(StandardNormal);
        let speed_units = self.cfg.gyro_scale * self.yaw_rate();
        let z = speed_units
            + self.cfg.gyro_bias
            + self.cfg.noise_add * white
            + self.cfg.noise_speed * speed_units.abs() * self.vib;
        let ex: f64 = self.rng.sample(StandardNormal);
        let ey: f64 = self.rng.sample(StandardNormal);
        GyroSample {
            t_us: self.t_us,
            xyz: [
                round_units(self.cfg.noise_add * ex),
                round_units(self.cfg.noise_add * ey),
                round_units(z),
            ],
        }
    }
}

/// Rounds to the nearest raw unit, saturating to the i16 range a real gyro register has.
fn round_units(v: f64) -> i32 {
    v.round().clamp(-32768.0, 32767.0) as i32
}
