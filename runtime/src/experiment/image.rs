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

use std::collections::HashMap;

use snn_rolls::{ChipImage, CommandKind, RouteSource};

use super::{ImageDescription, PopulationDesc};
use crate::interface::{
    CommandBinding, InterfaceError, MotorSpec, SensorBinding, stimulus_address,
};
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
        // Every count below (bins, values, targets) is bounded by the image's interface rules,
        // so they are checked before anything is allocated from them.
        img.validate_interface()
            .map_err(|e| err("image", &e.item.to_string(), e.problem.to_string()))?;
        let populations = img
            .meta
            .populations
            .iter()
            .map(|p| PopulationDesc {
                name: p.name.clone(),
                neurons: p.phys.clone(),
            })
            .collect();
        // Names are unique (validated); one pass over the routes keeps each sensor's and
        // command's targets in route order.
        let sensor_at: HashMap<&str, usize> = (0..)
            .zip(&img.sensors)
            .map(|(i, s)| (s.name.as_str(), i))
            .collect();
        let command_at: HashMap<&str, usize> = (0..)
            .zip(&img.commands)
            .map(|(i, c)| (c.name.as_str(), i))
            .collect();
        let mut sensor_targets: Vec<Vec<Vec<u32>>> = img
            .sensors
            .iter()
            .map(|s| vec![Vec::new(); s.bins as usize])
            .collect();
        let mut command_values: Vec<Vec<Vec<u32>>> = img
            .commands
            .iter()
            .map(|c| match c.kind {
                CommandKind::Select(n) => vec![Vec::new(); n as usize],
                CommandKind::Switch => vec![Vec::new()],
            })
            .collect();
        let mut sensor_rates = vec![Vec::new(); img.sensors.len()];
        let mut command_rates = vec![Vec::new(); img.commands.len()];
        for r in &img.routes {
            let a = stimulus_address(r.row, r.neuron);
            match &r.source {
                RouteSource::Tonic => {}
                RouteSource::Sensor { sensor, bin } => {
                    let Some(&k) = sensor_at.get(sensor.as_str()) else {
                        continue;
                    };
                    let bins = sensor_targets[k].len();
                    let slot = sensor_targets[k].get_mut(*bin as usize).ok_or_else(|| {
                        err("sensor", sensor, format!("route to bin {bin} of {bins}"))
                    })?;
                    slot.push(a);
                    sensor_rates[k].push(r.rate_hz);
                }
                RouteSource::Command { command, value } => {
                    let Some(&k) = command_at.get(command.as_str()) else {
                        continue;
                    };
                    let values = &mut command_values[k];
                    let n = values.len();
                    match value {
                        Some(v) => values
                            .get_mut(*v as usize)
                            .ok_or_else(|| {
                                err("command", command, format!("route for value {v} of {n}"))
                            })?
                            .push(a),
                        None => values.iter_mut().for_each(|vs| vs.push(a)),
                    }
                    command_rates[k].push(r.rate_hz);
                }
            }
        }
        let mut sensors = Vec::new();
        for ((s, targets), rates) in img.sensors.iter().zip(sensor_targets).zip(sensor_rates) {
            sensors.push(SensorBinding {
                name: s.name.clone(),
                channel: channel_index(&s.name, &s.channel)?,
                lo: s.lo,
                hi: s.hi,
                targets,
                rate_hz: single_rate("sensor", &s.name, &rates)?,
            });
        }
        let mut commands = Vec::new();
        for ((c, values), rates) in img.commands.iter().zip(command_values).zip(command_rates) {
            commands.push(CommandBinding {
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
            commands.push(CommandBinding {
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
