//! Sensor encoding: a gyro channel binned into ranges, the active bin's targets stimulated.

use serde::{Deserialize, Serialize};
use snn_rolls::limits;

use super::error::{check_addresses, check_rate};
use super::train::RegularTrain;
use super::{InterfaceError, StimulusTrains};

/// A sensor bound to the chip: a gyro channel binned into ranges, one set of stimulus targets
/// per bin. The image declares the sensor ([`snn_rolls::SensorSpec`]: name, channel,
/// range, bins) and its routes separately; [`crate::ImageDescription`] joins them
/// into this, the form the encoder drives.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorBinding {
    /// Name of the route (e.g. the population it feeds, `F`).
    pub name: String,
    /// Gyro axis: 0 = x, 1 = y, 2 = z (yaw).
    pub channel: usize,
    /// Lower edge of the first bin, raw units.
    pub lo: f64,
    /// Upper edge of the last bin, raw units.
    pub hi: f64,
    /// Per bin, the stimulus addresses to drive (the number of bins is `targets.len()`).
    pub targets: Vec<Vec<u32>>,
    /// Stimulation rate of the active bin's targets, Hz.
    pub rate_hz: f64,
}

impl SensorBinding {
    /// Number of bins.
    pub fn bins(&self) -> usize {
        self.targets.len()
    }

    /// The range `[lo, hi)` of bin `b` (the last one closed).
    pub fn bin_range(&self, b: usize) -> (f64, f64) {
        let w = (self.hi - self.lo) / self.bins().max(1) as f64;
        (self.lo + b as f64 * w, self.lo + (b + 1) as f64 * w)
    }

    /// The bin of a reading, clamped into the range.
    pub fn bin_of(&self, value: f64) -> usize {
        let n = self.bins().max(1);
        let w = (self.hi - self.lo) / n as f64;
        let b = ((value - self.lo) / w).floor();
        if b.is_nan() || b < 0.0 {
            0
        } else {
            (b as usize).min(n - 1)
        }
    }

    /// Checks the description.
    pub fn validate(&self) -> Result<(), InterfaceError> {
        let err = |p: String| InterfaceError {
            what: "sensor",
            name: self.name.clone(),
            problem: p,
        };
        if self.channel > 2 {
            return Err(err(format!(
                "channel must be 0, 1 or 2, got {}",
                self.channel
            )));
        }
        // The image's bounds: finite ends and a finite width, so every bin edge is a number.
        let within = |x: f64| x.abs() <= limits::SENSOR_RANGE_LIMIT;
        if !(within(self.lo) && within(self.hi) && self.hi > self.lo) {
            return Err(err(format!(
                "need lo < hi within ±{:e}, got {}..{}",
                limits::SENSOR_RANGE_LIMIT,
                self.lo,
                self.hi
            )));
        }
        if !(1..=limits::MAX_BINS as usize).contains(&self.targets.len()) {
            return Err(err(format!(
                "needs 1..={} bins, has {}",
                limits::MAX_BINS,
                self.targets.len()
            )));
        }
        check_rate("sensor", &self.name, self.rate_hz)?;
        check_addresses("sensor", &self.name, &self.targets)
    }
}

/// Bins gyro samples and stimulates the active bin's targets until the next sample.
#[derive(Clone, Debug)]
pub struct SensorEncoder {
    spec: SensorBinding,
    bin: Option<usize>,
    train: RegularTrain,
    /// Scratch for [`Self::trains`]: the slice's spike times.
    times: Vec<u64>,
}

impl SensorEncoder {
    /// An encoder for a valid spec; silent until the first sample.
    pub fn new(spec: SensorBinding) -> Result<SensorEncoder, InterfaceError> {
        spec.validate()?;
        Ok(SensorEncoder {
            train: RegularTrain::new(spec.rate_hz),
            spec,
            bin: None,
            times: Vec::new(),
        })
    }

    /// The description.
    pub fn spec(&self) -> &SensorBinding {
        &self.spec
    }

    /// Takes a sample (all three gyro axes); returns the new bin.
    pub fn sample(&mut self, xyz: [i32; 3]) -> usize {
        let b = self.spec.bin_of(f64::from(xyz[self.spec.channel]));
        self.bin = Some(b);
        b
    }

    /// The bin of the last sample.
    pub fn bin(&self) -> Option<usize> {
        self.bin
    }

    /// Appends the stimuli for `[from, to)` as trains to `out`: their expanded form is
    /// what [`Self::stimuli`] gives.
    pub fn trains(&mut self, from: u64, to: u64, out: &mut StimulusTrains) {
        let targets = self.bin.map(|b| &self.spec.targets[b]);
        let times = &mut self.times;
        times.clear();
        self.train
            .emit(from, to, targets.is_some(), |t| times.push(t));
        if let Some(targets) = targets {
            out.push_times(times, targets);
        }
    }

    /// Appends the stimuli for `[from, to)` (time order) to `out`.
    pub fn stimuli(&mut self, from: u64, to: u64, out: &mut Vec<(u64, u32)>) {
        let targets = self.bin.map(|b| &self.spec.targets[b]);
        self.train.emit(from, to, targets.is_some(), |t| {
            for &a in targets.into_iter().flatten() {
                out.push((t, a));
            }
        });
    }
}
