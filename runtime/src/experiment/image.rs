//! From a compiled [`ChipImage`] to the [`ImageDescription`] the loop and experiments use.
//!
//! The image's host-side part names sensors, commands, routes (spike streams onto virtual rows)
//! and taps (counted motor outputs). This groups the routes per sensor bin and per command value:
//!
//! - a route with source `Sensor { sensor, bin }` becomes a target of that bin of the sensor;
//! - `Command { command, value: Some(v) }` a target of value `v`; `value: None` ("any value") a
//!   target of every value; a switch command has one value;
//! - `Tonic` routes become commands `tonic` (one per distinct rate: `tonic`, `tonic_1`, ...) that are
//!   on from t = 0;
//! - a tap becomes a motor decoder (`window_s`, `gain`, `clamp` rounded; no clamp = ±100, the
//!   firmware's range).
//!
//! The encoders drive all targets of one sensor or command with one regular train, so every route
//! of a sensor (or command) must have the same rate; an image mixing rates there is reported.
//! Sensor channels: `gyro` and `gyro_z` are the yaw axis (2), `gyro_x` 0, `gyro_y` 1.

use snn_rolls::image::{ChipImage, CommandKind, RouteSource};

use super::{ImageDescription, PopulationDesc};
use crate::interface::{CommandSpec, InterfaceError, MotorSpec, SensorSpec, stimulus_address};
use crate::plant::Time;

fn err(what: &'static str, name: &str, problem: impl Into<String>) -> InterfaceError {
    InterfaceError {
        what,
        name: name.to_string(),
        problem: problem.into(),
    }
}

/// The one rate of a group of routes, or an error naming the mismatch.
fn single_rate(what: &'static str, name: &str, rates: &[f64]) -> Result<f64, InterfaceError> {
    let Some(&first) = rates.first() else {
        return Err(err(what, name, "no route stimulates it"));
    };
    if rates.iter().any(|&r| (r - first).abs() > 1e-9) {
        return Err(err(
            what,
            name,
            format!(
                "its routes use different rates ({rates:?} Hz); one rate per {what} is supported"
            ),
        ));
    }
    Ok(first)
}

fn channel_index(name: &str, channel: &str) -> Result<usize, InterfaceError> {
    match channel {
        "gyro" | "gyro_z" | "yaw" => Ok(2),
        "gyro_x" => Ok(0),
        "gyro_y" => Ok(1),
        other => Err(err(
            "sensor",
            name,
            format!(
                "unknown plant channel `{other}` (the Pushbot has gyro, gyro_x, gyro_y, gyro_z)"
            ),
        )),
    }
}

impl ImageDescription {
    /// Builds the description of a compiled image (populations, sensors, commands, taps).
    pub fn from_chip_image(img: &ChipImage) -> Result<ImageDescription, InterfaceError> {
        let populations = img
            .meta
            .populations
            .iter()
            .map(|p| PopulationDesc {
                name: p.name.clone(),
                neurons: p.phys.clone(),
            })
            .collect();
        let mut sensors = Vec::new();
        for s in &img.sensors {
            let bins = s.bins as usize;
            let mut targets = vec![Vec::new(); bins];
            let mut rates = Vec::new();
            for r in &img.routes {
                if let RouteSource::Sensor { sensor, bin } = &r.source
                    && *sensor == s.name
                {
                    let slot = targets.get_mut(*bin as usize).ok_or_else(|| {
                        err("sensor", &s.name, format!("route to bin {bin} of {bins}"))
                    })?;
                    slot.push(stimulus_address(r.row, r.neuron));
                    rates.push(r.rate_hz);
                }
            }
            sensors.push(SensorSpec {
                name: s.name.clone(),
                channel: channel_index(&s.name, &s.channel)?,
                lo: s.lo,
                hi: s.hi,
                targets,
                rate_hz: single_rate("sensor", &s.name, &rates)?,
            });
        }
        let mut commands = Vec::new();
        for c in &img.commands {
            let n = match c.kind {
                CommandKind::Select(n) => n as usize,
                CommandKind::Switch => 1,
            };
            let mut values = vec![Vec::new(); n];
            let mut rates = Vec::new();
            for r in &img.routes {
                let RouteSource::Command { command, value } = &r.source else {
                    continue;
                };
                if *command != c.name {
                    continue;
                }
                let a = stimulus_address(r.row, r.neuron);
                match value {
                    Some(v) => values
                        .get_mut(*v as usize)
                        .ok_or_else(|| {
                            err("command", &c.name, format!("route for value {v} of {n}"))
                        })?
                        .push(a),
                    None => values.iter_mut().for_each(|vs| vs.push(a)),
                }
                rates.push(r.rate_hz);
            }
            commands.push(CommandSpec {
                name: c.name.clone(),
                values,
                rate_hz: single_rate("command", &c.name, &rates)?,
                initial: None,
            });
        }
        // Tonic drives, grouped by rate in order of first appearance.
        let mut tonic: Vec<(f64, Vec<u32>)> = Vec::new();
        for r in img.routes.iter().filter(|r| r.source == RouteSource::Tonic) {
            let a = stimulus_address(r.row, r.neuron);
            match tonic
                .iter_mut()
                .find(|(rate, _)| (rate - r.rate_hz).abs() < 1e-9)
            {
                Some((_, v)) => v.push(a),
                None => tonic.push((r.rate_hz, vec![a])),
            }
        }
        for (k, (rate, addrs)) in tonic.into_iter().enumerate() {
            commands.push(CommandSpec {
                name: if k == 0 {
                    "tonic".into()
                } else {
                    format!("tonic_{k}")
                },
                values: vec![addrs],
                rate_hz: rate,
                initial: Some(0),
            });
        }
        let motors = img
            .taps
            .iter()
            .map(|t| {
                let (min, max) = t.clamp.unwrap_or((-100.0, 100.0));
                MotorSpec {
                    name: t.motor.clone(),
                    neurons: t.neurons.clone(),
                    window: Time::from_secs(t.window_s),
                    gain: t.gain,
                    offset: t.offset,
                    min: min.round() as i32,
                    max: max.round() as i32,
                }
            })
            .collect();
        Ok(ImageDescription {
            populations,
            sensors,
            commands,
            motors,
        })
    }
}
