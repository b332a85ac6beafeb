//! The integral law of the fake chips in the closed-loop tests, and the interface they are driven
//! through: feedback F on sensor channel 2 (row 515), the goal command (row 516), motor Mr.

use snn_runtime::Time;
use snn_runtime::{CommandBinding, MotorSpec, SensorBinding, stimulus_address};
use snn_runtime::{ImageDescription, PopulationDesc};

/// The fake controller's state: command level `m` (0..4), the stimulated feedback bin `f`, the
/// inhibited goal `g`, and the time `t` in µs, stepped 1 ms at a time.
#[derive(Default)]
pub struct Law {
    pub m: usize,
    pub f: Option<usize>,
    pub g: Option<usize>,
    pub t: u64,
}

impl Law {
    /// Notes which of the five feedback neurons from `f0` is stimulated and which of the five
    /// goal neurons from `g0` is inhibited.
    pub fn read(&mut self, stimuli: &[(u64, u32)], f0: u8, g0: u8) {
        for &(_, a) in stimuli {
            let (row, n) = (a / 256, (a % 256) as u8);
            if row == 515 && (f0..f0 + 5).contains(&n) {
                self.f = Some(usize::from(n - f0));
            }
            if row == 516 && (g0..g0 + 5).contains(&n) {
                self.g = Some(usize::from(n - g0));
            }
        }
    }

    /// Advances 1 ms; every 400 ms the level moves one step towards the goal.
    pub fn tick(&mut self) {
        self.t += 1_000;
        if self.t.is_multiple_of(400_000)
            && let (Some(f), Some(g)) = (self.f, self.g)
        {
            if f < g && self.m < 4 {
                self.m += 1;
            } else if f > g && self.m > 0 {
                self.m -= 1;
            }
        }
    }
}

/// The image description of a fake chip with `populations`, its five feedback neurons from `f0`,
/// five goal neurons from `g0` and five rate-coded motor neurons from `mr0`.
pub fn image(populations: Vec<PopulationDesc>, f0: u8, g0: u8, mr0: u8) -> ImageDescription {
    let targets = |row: u16, a: u8| (a..a + 5).map(|n| vec![stimulus_address(row, n)]).collect();
    ImageDescription {
        populations,
        sensors: vec![SensorBinding {
            name: "F".into(),
            channel: 2,
            lo: 0.0,
            hi: 2000.0,
            targets: targets(515, f0),
            rate_hz: 800.0,
        }],
        commands: vec![CommandBinding {
            name: "goal".into(),
            values: targets(516, g0),
            rate_hz: 800.0,
            initial: None,
        }],
        motors: vec![MotorSpec {
            name: "Mr".into(),
            neurons: (mr0..mr0 + 5).collect(),
            window: Time::from_ms(100),
            gain: 1.0,
            offset: 0.0,
            min: 0,
            max: 100,
        }],
    }
}
