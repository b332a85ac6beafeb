//! Motor decoding: output spikes counted per window, the count turned into a speed command.

use serde::{Deserialize, Serialize};
use snn_rolls::limits;

use super::InterfaceError;
use crate::plant::Time;

/// A motor tap: count the spikes of `neurons` per window,
/// command = clamp(round(gain × count + offset)).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorSpec {
    /// Name of the tap (e.g. `Mr`).
    pub name: String,
    /// The physical neurons counted.
    pub neurons: Vec<u8>,
    /// Counting window (the paper: 100 ms).
    pub window: Time,
    /// Command steps per spike.
    pub gain: f64,
    /// Constant added before rounding (0 unless the source writes one).
    #[serde(default)]
    pub offset: f64,
    /// Lowest command sent.
    pub min: i32,
    /// Highest command sent.
    pub max: i32,
}

/// One decoded motor command.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MotorUpdate {
    /// End of the window, µs: the time the command is sent.
    pub t_us: u64,
    /// Spikes counted in the window.
    pub count: u32,
    /// The command.
    pub command: i32,
}

/// Counts output spikes per window and turns the count into a speed command.
#[derive(Clone, Debug)]
pub struct MotorDecoder {
    spec: MotorSpec,
    counted: Vec<bool>,
    window_end: u64,
    count: u32,
}

impl MotorDecoder {
    /// A decoder whose first window is `[0, window)`.
    pub fn new(spec: MotorSpec) -> Result<MotorDecoder, InterfaceError> {
        let err = |p: &str| InterfaceError {
            what: "motor",
            name: spec.name.clone(),
            problem: p.to_string(),
        };
        // The image's window bounds: one update per window, so a µs window would flood the
        // run with updates and a huge one overflow the window's end.
        let (lo, hi) = limits::WINDOW_RANGE_S;
        if !(Time::from_secs(lo)..=Time::from_secs(hi)).contains(&spec.window) {
            return Err(err(&format!(
                "window must be within {lo} ..= {hi} s, got {} µs",
                spec.window.us()
            )));
        }
        if !spec.gain.is_finite() || !spec.offset.is_finite() || spec.min > spec.max {
            return Err(err("need a finite gain and offset and min <= max"));
        }
        if spec.neurons.is_empty() {
            return Err(err("counts no neuron"));
        }
        let mut counted = vec![false; snn_rolls::NEURONS];
        for &n in &spec.neurons {
            counted[usize::from(n)] = true;
        }
        Ok(MotorDecoder {
            window_end: spec.window.us(),
            spec,
            counted,
            count: 0,
        })
    }

    /// The description.
    pub fn spec(&self) -> &MotorSpec {
        &self.spec
    }

    /// The command for a count.
    pub fn command_for(&self, count: u32) -> i32 {
        let u = (self.spec.gain * f64::from(count) + self.spec.offset).round();
        u.clamp(f64::from(self.spec.min), f64::from(self.spec.max)) as i32
    }

    /// Counts `spikes` (time order) and closes every window ending at or before `until_us`,
    /// appending one update per closed window.
    pub fn feed(&mut self, spikes: &[(u64, u8)], until_us: u64, out: &mut Vec<MotorUpdate>) {
        for &(t, n) in spikes {
            while t >= self.window_end {
                self.close(out);
            }
            if self.counted[usize::from(n)] {
                self.count += 1;
            }
        }
        while until_us >= self.window_end {
            self.close(out);
        }
    }

    fn close(&mut self, out: &mut Vec<MotorUpdate>) {
        out.push(MotorUpdate {
            t_us: self.window_end,
            count: self.count,
            command: self.command_for(self.count),
        });
        self.count = 0;
        self.window_end += self.spec.window.us();
    }
}
