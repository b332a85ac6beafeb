//! Plant parameters (`[plant]` section of an experiment file) and durations with units.
//!
//! Every number of the Pushbot model lives in [`PlantConfig`]; defaults follow
//! `rolls-chip.md` §5.2 and the calibration written out in `docs/experiments.md`:
//! `k_g·r·G/D = 40.0` gyro units per command step above a dead zone of 5 steps, so the steady gyro
//! at u = 10, 20, 30, 40, 50 is 200, 600, 1000, 1400, 1800 units, the centres of the five
//! controller bins over 0..2000, and u ≈ 30 sits at the paper's operating point (≈ 1012 units).

use std::fmt;

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A point in time or a duration, stored in microseconds.
///
/// In TOML it is written either as a string with a unit (`"16 s"`, `"500 ms"`, `"250 us"`,
/// `"2 min"`) or as a bare number of **seconds** (`16`, `0.5`). Anything else (a negative value, an
/// unknown unit, no number) is a deserialisation error at the value's location.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Time(pub u64);

impl Time {
    /// A time of `s` seconds (rounded to the microsecond; negative clamps to 0).
    pub fn from_secs(s: f64) -> Time {
        Time((s * 1e6).round().max(0.0) as u64)
    }

    /// A time of `ms` milliseconds.
    pub fn from_ms(ms: u64) -> Time {
        Time(ms * 1000)
    }

    /// The time in microseconds.
    pub fn us(self) -> u64 {
        self.0
    }

    /// The time in seconds.
    pub fn secs(self) -> f64 {
        self.0 as f64 * 1e-6
    }

    /// Parses `"<number> <unit>"` with unit `us`, `ms`, `s` or `min` (space optional).
    pub fn parse(text: &str) -> Result<Time, TimeError> {
        let t = text.trim();
        let split = t
            .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == '-' || c == '+' || c == 'e'))
            .unwrap_or(t.len());
        let (num, unit) = t.split_at(split);
        let value: f64 = num
            .trim()
            .parse()
            .map_err(|_| TimeError::NotANumber(text.to_string()))?;
        let scale = match unit.trim() {
            "us" | "µs" => 1e-6,
            "ms" => 1e-3,
            "s" => 1.0,
            "min" => 60.0,
            "" => {
                return Err(TimeError::NoUnit {
                    text: text.to_string(),
                    value,
                });
            }
            other => {
                return Err(TimeError::UnknownUnit {
                    text: text.to_string(),
                    unit: other.to_string(),
                });
            }
        };
        Time::checked_secs(value * scale).map_err(|why| TimeError::OutOfRange {
            text: text.to_string(),
            why,
        })
    }

    /// The bound of every time in an experiment file, in µs (exclusive): 10^9 s. Below it a time
    /// in µs stays under 2^53, so times and sums of two times are exact as f64 and u64.
    pub const MAX_US: u64 = 1_000_000_000_000_000;

    /// `s` seconds as a time, or why it cannot be one (negative, not finite, too long).
    fn checked_secs(s: f64) -> Result<Time, TimeRange> {
        if s.is_nan() || s == f64::INFINITY || s == f64::NEG_INFINITY {
            Err(TimeRange::NotFinite)
        } else if s < 0.0 {
            Err(TimeRange::Negative)
        } else {
            let t = Time::from_secs(s);
            if t.0 >= Time::MAX_US {
                Err(TimeRange::TooLong)
            } else {
                Ok(t)
            }
        }
    }
}

/// Why a text is not a [`Time`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TimeError {
    /// No number where the time starts.
    #[error("`{0}` is not a time: expected e.g. \"16 s\" or \"500 ms\"")]
    NotANumber(String),
    /// A number without a unit.
    #[error("`{text}` has no unit: write \"{value} s\" (or a bare number of seconds)")]
    NoUnit {
        /// The text.
        text: String,
        /// Its number.
        value: f64,
    },
    /// A unit other than `us`, `ms`, `s` or `min`.
    #[error("unknown time unit `{unit}` in `{text}`: use us, ms, s or min")]
    UnknownUnit {
        /// The text.
        text: String,
        /// Its unit.
        unit: String,
    },
    /// A number that is no time.
    #[error("`{text}` {why}")]
    OutOfRange {
        /// The text.
        text: String,
        /// What is wrong with the number.
        why: TimeRange,
    },
}

/// Why a number of seconds is not a [`Time`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TimeRange {
    /// NaN or infinite.
    #[error("is not a finite time")]
    NotFinite,
    /// Below zero.
    #[error("is negative: times are >= 0")]
    Negative,
    /// At or beyond [`Time::MAX_US`].
    #[error("is too long: times must be below 1e9 s (about 31.7 years)")]
    TooLong,
}

impl fmt::Display for Time {
    /// Prints whole seconds, else whole milliseconds, else microseconds: `16 s`, `500 ms`, `1250 us`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_multiple_of(1_000_000) {
            write!(f, "{} s", self.0 / 1_000_000)
        } else if self.0.is_multiple_of(1000) {
            write!(f, "{} ms", self.0 / 1000)
        } else {
            write!(f, "{} us", self.0)
        }
    }
}

impl Serialize for Time {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl<'de> Deserialize<'de> for Time {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Time, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Time;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a time such as \"16 s\", \"500 ms\" or a number of seconds")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Time, E> {
                Time::parse(v).map_err(E::custom)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Time, E> {
                Time::checked_secs(v as f64).map_err(|why| E::custom(format!("time {v} s {why}")))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Time, E> {
                Time::checked_secs(v as f64).map_err(|why| E::custom(format!("time {v} s {why}")))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Time, E> {
                Time::checked_secs(v).map_err(|why| E::custom(format!("time {v} s {why}")))
            }
        }
        d.deserialize_any(V)
    }
}

/// What the hold-back perturbation does to the driven track.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum HoldKind {
    /// A hand stops the robot: viscous load `stall_drag` (huge), so the track barely moves.
    Stall,
    /// Strong viscous drag `drag`: the steady speed is divided by `1 + drag`.
    Drag,
}

/// The hold-back perturbation (`[plant.hold]`): how strong it is and how fast it comes and goes.
/// When it happens is set by the experiment's `hold` events.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HoldConfig {
    /// `stall` (default) or `drag`.
    pub kind: HoldKind,
    /// Extra viscous load h₀ for `drag` (dimensionless, relative to the motor's own damping).
    pub drag: f64,
    /// Load used for `stall`: large enough that the speed falls below 0.1 % of the free speed.
    pub stall_drag: f64,
    /// Linear ramp at the start and end of the hold (default 100 ms).
    pub ramp: Time,
}

impl Default for HoldConfig {
    fn default() -> Self {
        HoldConfig {
            kind: HoldKind::Stall,
            drag: 2.0,
            stall_drag: 1000.0,
            ramp: Time::from_ms(100),
        }
    }
}

/// All parameters of the Pushbot plant (`[plant]` in an experiment file).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// Motor time constant τ_m (default 150 ms).
    pub tau_m: Time,
    /// Dead zone u_dz in command steps: φ(u) = sign(u)·max(|u| − u_dz, 0) (default 5).
    pub dead_zone: f64,
    /// Commands are clipped to ±`saturation` (default 100, the firmware's limit).
    pub saturation: i32,
    /// Command latency L between sending `!MV0=` and the motor seeing it (default 10 ms).
    pub latency: Time,
    /// Motor gain G: sprocket speed per command step above the dead zone, rad/s (default 0.19268).
    pub motor_gain: f64,
    /// Sprocket radius r in metres (0.019, NCSRobotLib `PushBot.cpp`).
    pub wheel_radius: f64,
    /// Track separation D in metres (0.086); the robot pivots on the idle track: Ω = r·ω / D.
    pub track_separation: f64,
    /// Gyro scale k_g in raw units per rad/s (939.66 = 16.4 LSB/(°/s), the ±2000 °/s range).
    pub gyro_scale: f64,
    /// Gyro offset b in raw units (0 after bias removal).
    pub gyro_bias: f64,
    /// Gyro sampling period (default 5 ms = 200 Hz, `!S+128,5`).
    pub sample_period: Time,
    /// White measurement noise σ_add in raw units (default 20).
    pub noise_add: f64,
    /// Track-vibration noise: std as a fraction of the mean gyro reading (default 0.0806, so
    /// that the total std is 84 units at 1012 units).
    pub noise_speed: f64,
    /// Low-pass time constant of the vibration noise (default 20 ms; 0 = white).
    pub noise_tau: Time,
    /// Integration step of the motor (default 1 ms; the update is exact for piecewise-constant input).
    pub step: Time,
    /// The hold-back perturbation.
    pub hold: HoldConfig,
}

impl Default for PlantConfig {
    fn default() -> Self {
        PlantConfig {
            tau_m: Time::from_ms(150),
            dead_zone: 5.0,
            saturation: 100,
            latency: Time::from_ms(10),
            motor_gain: 0.19268,
            wheel_radius: 0.019,
            track_separation: 0.086,
            gyro_scale: 939.66,
            gyro_bias: 0.0,
            sample_period: Time::from_ms(5),
            noise_add: 20.0,
            noise_speed: 0.0806,
            noise_tau: Time::from_ms(20),
            step: Time::from_ms(1),
            hold: HoldConfig::default(),
        }
    }
}

impl PlantConfig {
    /// Raw gyro units per command step above the dead zone at steady state: k_g·r·G/D.
    pub fn units_per_step(&self) -> f64 {
        self.gyro_scale * self.wheel_radius * self.motor_gain / self.track_separation
    }

    /// φ(u): the command after clipping and the dead zone, in steps.
    pub fn effective_command(&self, u: i32) -> f64 {
        let u = u.clamp(-self.saturation, self.saturation) as f64;
        u.signum() * (u.abs() - self.dead_zone).max(0.0)
    }

    /// The noise-free steady gyro reading for a constant command `u` and no load.
    pub fn steady_gyro(&self, u: i32) -> f64 {
        self.units_per_step() * self.effective_command(u) + self.gyro_bias
    }

    /// The std of the gyro noise at a mean reading `mean` (white + vibration, independent).
    pub fn noise_std(&self, mean: f64) -> f64 {
        (self.noise_add.powi(2) + (self.noise_speed * mean).powi(2)).sqrt()
    }

    /// Checks ranges (the table in `docs/experiments.md` §1); returns `(field, problem)` pairs,
    /// empty when valid. The bounds keep every product of the model finite (the largest reading
    /// they allow is about 10^15 units, noise included, before the gyro's i16 saturation) and say
    /// what the numbers mean: a bias or noise beyond the 16-bit register only saturates it.
    pub fn problems(&self) -> Vec<(&'static str, String)> {
        let mut p = Vec::new();
        let mut pos = |name: &'static str, v: f64| {
            if !(v.is_finite() && v > 0.0) {
                p.push((name, format!("must be > 0, got {v}")));
            }
        };
        pos("tau_m", self.tau_m.secs());
        pos("sample_period", self.sample_period.secs());
        pos("step", self.step.secs());
        // (field, value, lowest, highest, lowest excluded)
        let ranges: [(&'static str, f64, f64, f64, bool); 10] = [
            ("dead_zone", self.dead_zone, 0.0, 100.0, false),
            ("motor_gain", self.motor_gain, 0.0, 1000.0, true),
            ("wheel_radius", self.wheel_radius, 0.0, 1.0, true),
            (
                "track_separation",
                self.track_separation,
                0.001,
                10.0,
                false,
            ),
            ("gyro_scale", self.gyro_scale, 0.0, 1e6, true),
            ("gyro_bias", self.gyro_bias, -32768.0, 32767.0, false),
            ("noise_add", self.noise_add, 0.0, 32767.0, false),
            ("noise_speed", self.noise_speed, 0.0, 10.0, false),
            ("hold.drag", self.hold.drag, 0.0, 1e6, false),
            ("hold.stall_drag", self.hold.stall_drag, 0.0, 1e6, false),
        ];
        for (name, v, lo, hi, open) in ranges {
            let above = if open { v > lo } else { v >= lo };
            if !(v.is_finite() && above && v <= hi) {
                let (lo_, hi_, v_) = (short(lo), short(hi), short(v));
                let want = if open {
                    format!("> {lo_} and <= {hi_}")
                } else {
                    format!("in {lo_}..={hi_}")
                };
                p.push((name, format!("must be {want}, got {v_}")));
            }
        }
        if !(1..=100).contains(&self.saturation) {
            p.push((
                "saturation",
                format!("must be in 1..=100, got {}", self.saturation),
            ));
        }
        if !self
            .sample_period
            .us()
            .is_multiple_of(self.step.us().max(1))
        {
            p.push((
                "sample_period",
                format!("must be a multiple of step ({})", self.step),
            ));
        }
        p
    }
}

/// A number for a message: plain when short, else in exponent form (`1e300`, not 301 digits).
fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
