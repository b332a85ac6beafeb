//! The robot boundary: the Pushbot's ASCII command set, and the simulated Pushbot behind it.
//!
//! The loop talks to a robot only through [`Robot`], in the eDVS/Pushbot protocol
//! (`rolls-chip.md` §5.1; NCSRobotLib `PushBot.cpp`, `EDVSDevice.cpp`):
//!
//! | direction | line | meaning |
//! | --- | --- | --- |
//! | to robot | `!M+` / `!M-` | enable / disable the motor driver |
//! | to robot | `!MV0=<v>` / `!MV1=<v>` | velocity of motor 0 / 1, integer clipped to [−100, 100] |
//! | to robot | `!S+128,<ms>` / `!S-` | stream the gyro every `<ms>` ms (`!S+128,5` = 200 Hz) / stop |
//! | from robot | `-S7 x y z` | one raw gyro sample (signed integers; z is yaw) |
//!
//! [`SimPushbot`] implements the trait on top of [`Plant`]: it parses command lines (clear errors
//! for malformed ones), drives motor 0 of the plant (the one driven track; motor 1 is accepted and
//! ignored because the robot pivots on it), and answers with `-S7` lines time-stamped with the
//! simulated time. A TCP implementation for a real robot fits the same trait: `send` writes a line,
//! `poll` reads lines until the host clock reaches `until_us`.

use crate::plant::{Plant, PlantConfig, PlantError};

/// A command line sent to the robot, parsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RobotCommand {
    /// `!M+` (true) or `!M-` (false).
    EnableMotors(bool),
    /// `!MV<motor>=<v>`, v already clipped to [−100, 100].
    Velocity {
        /// Motor index (0 or 1).
        motor: u8,
        /// Velocity command.
        value: i32,
    },
    /// `!S+<mask>,<period_ms>`.
    StreamOn {
        /// Sensor bit mask (128 = gyro).
        mask: u32,
        /// Streaming period in ms.
        period_ms: u32,
    },
    /// `!S-`.
    StreamOff,
}

/// A line the robot sent back, parsed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RobotReply {
    /// `-S7 x y z`: raw gyro sample.
    Gyro([i32; 3]),
}

/// A malformed line, or a robot that cannot do what was asked.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RobotError {
    /// The line does not follow the protocol; `column` is the 1-based character where it breaks.
    #[error("malformed line `{line}` at column {column}: {reason}")]
    Malformed {
        /// The whole line.
        line: String,
        /// 1-based column of the problem.
        column: usize,
        /// What was expected.
        reason: String,
    },
    /// A well-formed command this robot does not support.
    #[error("unsupported command `{0}`")]
    Unsupported(String),
    /// The robot's plant configuration is invalid.
    #[error(transparent)]
    Plant(#[from] PlantError),
}

fn malformed(line: &str, column: usize, reason: impl Into<String>) -> RobotError {
    RobotError::Malformed {
        line: line.to_string(),
        column,
        reason: reason.into(),
    }
}

/// Parses a decimal integer starting at byte `at` of `line`, for error columns.
fn int_at(line: &str, at: usize, what: &str) -> Result<i64, RobotError> {
    let s = line.get(at..).unwrap_or("");
    s.trim().parse::<i64>().map_err(|_| {
        malformed(
            line,
            at + 1,
            format!("expected an integer {what}, found `{s}`"),
        )
    })
}

/// Parses one command line (without the trailing newline; surrounding whitespace is ignored).
pub fn parse_command(line: &str) -> Result<RobotCommand, RobotError> {
    let l = line.trim_end_matches(['\r', '\n']).trim();
    if !l.starts_with('!') {
        return Err(malformed(l, 1, "commands start with `!`"));
    }
    match l {
        "!M+" => return Ok(RobotCommand::EnableMotors(true)),
        "!M-" => return Ok(RobotCommand::EnableMotors(false)),
        "!S-" => return Ok(RobotCommand::StreamOff),
        _ => {}
    }
    if let Some(rest) = l.strip_prefix("!MV") {
        let eq = rest
            .find('=')
            .ok_or_else(|| malformed(l, l.len() + 1, "expected `=` in `!MV<motor>=<v>`"))?;
        let motor = match &rest[..eq] {
            "0" => 0,
            "1" => 1,
            m => {
                return Err(malformed(
                    l,
                    4,
                    format!("motor must be 0 or 1, found `{m}`"),
                ));
            }
        };
        let v = int_at(l, 3 + eq + 1, "velocity")?;
        return Ok(RobotCommand::Velocity {
            motor,
            value: v.clamp(-100, 100) as i32,
        });
    }
    if let Some(rest) = l.strip_prefix("!S+") {
        let comma = rest
            .find(',')
            .ok_or_else(|| malformed(l, l.len() + 1, "expected `,` in `!S+<mask>,<ms>`"))?;
        let mask = int_at(&l[..3 + comma], 3, "sensor mask")?;
        let period = int_at(l, 3 + comma + 1, "period in ms")?;
        let mask = u32::try_from(mask).map_err(|_| malformed(l, 4, "mask out of range"))?;
        let period_ms = u32::try_from(period)
            .ok()
            .filter(|&p| p > 0)
            .ok_or_else(|| malformed(l, 3 + comma + 2, "period must be a positive integer"))?;
        return Ok(RobotCommand::StreamOn { mask, period_ms });
    }
    Err(RobotError::Unsupported(l.to_string()))
}

/// Parses one reply line from the robot (`-S7 x y z`).
pub fn parse_reply(line: &str) -> Result<RobotReply, RobotError> {
    let l = line.trim_end_matches(['\r', '\n']).trim();
    let rest = l
        .strip_prefix("-S7")
        .ok_or_else(|| malformed(l, 1, "expected a gyro line `-S7 x y z`"))?;
    let mut xyz = [0i32; 3];
    let mut fields = rest.split_whitespace();
    for (k, slot) in xyz.iter_mut().enumerate() {
        let f = fields
            .next()
            .ok_or_else(|| malformed(l, l.len() + 1, format!("expected 3 values, found {k}")))?;
        let col = l.find(f).map_or(l.len(), |c| c + 1);
        *slot = f
            .parse()
            .map_err(|_| malformed(l, col, format!("`{f}` is not an integer")))?;
    }
    if let Some(extra) = fields.next() {
        let col = l.rfind(extra).map_or(l.len(), |c| c + 1);
        return Err(malformed(l, col, "more than 3 values"));
    }
    Ok(RobotReply::Gyro(xyz))
}

/// A robot spoken to in Pushbot command lines, on the host's microsecond clock.
pub trait Robot {
    /// Sends one command line (no newline), at the robot's current time.
    fn send(&mut self, line: &str) -> Result<(), RobotError>;
    /// Returns every line received up to host time `until_us`, with its receive time, in order.
    fn poll(&mut self, until_us: u64) -> Result<Vec<(u64, String)>, RobotError>;
    /// The robot's notion of now (the last `until_us` polled).
    fn now_us(&self) -> u64;
}

/// The simulated Pushbot: a [`Plant`] behind the real command set.
#[derive(Clone, Debug)]
pub struct SimPushbot {
    plant: Plant,
    motors_enabled: bool,
    /// Gyro streaming period in µs, if streaming.
    stream_us: Option<u64>,
    next_emit_us: u64,
    last_velocity: i32,
}

impl SimPushbot {
    /// A robot at rest, motors disabled, not streaming.
    pub fn new(cfg: &PlantConfig, seed: u64) -> Result<SimPushbot, RobotError> {
        Ok(SimPushbot {
            plant: Plant::new(cfg, seed)?,
            motors_enabled: false,
            stream_us: None,
            next_emit_us: 0,
            last_velocity: 0,
        })
    }

    /// The plant inside (for the trace: true speed, perturbation, applied command).
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The plant, mutable (the experiment schedules holds on it).
    pub fn plant_mut(&mut self) -> &mut Plant {
        &mut self.plant
    }

    /// The last velocity sent to motor 0 (whether or not the driver is enabled).
    pub fn last_velocity(&self) -> i32 {
        self.last_velocity
    }
}

impl Robot for SimPushbot {
    fn send(&mut self, line: &str) -> Result<(), RobotError> {
        match parse_command(line)? {
            RobotCommand::EnableMotors(on) => {
                self.motors_enabled = on;
                let u = if on { self.last_velocity } else { 0 };
                self.plant.command(u);
            }
            RobotCommand::Velocity { motor: 0, value } => {
                self.last_velocity = value;
                if self.motors_enabled {
                    self.plant.command(value);
                }
            }
            // The idle track: the robot pivots on it, so its command has no effect here.
            RobotCommand::Velocity { .. } => {}
            RobotCommand::StreamOn { mask, period_ms } => {
                if mask & 128 == 0 {
                    return Err(RobotError::Unsupported(format!(
                        "{line} (the simulated Pushbot only streams the gyro, mask 128)"
                    )));
                }
                let period = u64::from(period_ms) * 1000;
                self.stream_us = Some(period);
                self.next_emit_us = self.plant.now_us() + period;
            }
            RobotCommand::StreamOff => self.stream_us = None,
        }
        Ok(())
    }

    fn poll(&mut self, until_us: u64) -> Result<Vec<(u64, String)>, RobotError> {
        let samples = self.plant.advance(until_us);
        let mut out = Vec::new();
        if let Some(period) = self.stream_us {
            // The firmware reports the latest gyro reading at its own period.
            for s in samples {
                if s.t_us >= self.next_emit_us {
                    let [x, y, z] = s.xyz;
                    out.push((s.t_us, format!("-S7 {x} {y} {z}")));
                    self.next_emit_us += period;
                }
            }
        }
        Ok(out)
    }

    fn now_us(&self) -> u64 {
        self.plant.now_us()
    }
}
