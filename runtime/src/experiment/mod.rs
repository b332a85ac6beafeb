//! Experiment files: a duration, seeds, plant settings and a timed schedule, checked before a run.
//!
//! ```toml
//! duration = "40 s"          # times: "16 s", "500 ms", "250 us", "2 min", or a number of seconds
//! chip_seed = 1              # the emulated chip instance (mismatch)
//! plant_seed = 1             # the plant's noise
//! goal = "goal"              # the command whose value is the goal bin (default "goal")
//! [plant]                    # PlantConfig, every key optional
//! tau_m = "150 ms"
//! [metrics]                  # MetricsConfig
//! settle_hold = "1 s"
//! [[event]]                  # one action per event, in time order
//! at = "0 s"
//! set = "goal"               # set an indexed command to `value`
//! value = 1
//! [[event]]
//! at = "16 s"
//! hold = "8 s"               # hold the robot back for 8 s
//! ```
//!
//! Actions: `set = NAME, value = V`; `off = NAME`; `switch = NAME, on = BOOL` (a one-valued
//! command, e.g. `freeze_feedback`); `hold = LENGTH`; `learning = BOOL`;
//! `probe = NAME, length = LENGTH` (a named window whose metrics are reported).
//!
//! Errors are data with byte spans into the file and 1-based line:column: TOML syntax, unknown
//! keys, wrong units (from the TOML parser's spans), and after parsing: an event with no or two
//! actions, events out of order, events or windows past the end. [`Experiment::check`] then
//! validates names and values against the [`ImageDescription`] of the chip image, still before
//! anything runs.

mod image;
mod runner;

use std::fmt;
use std::ops::Range;

use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::interface::{CommandSpec, MotorSpec, SensorSpec};
use crate::metrics::MetricsConfig;
use crate::plant::{PlantConfig, Time};

pub use runner::{HoldBack, OutputError, Progress, RunError, RunOutput, Runner, write_outputs};

/// One located problem in an experiment file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct ExperimentError {
    /// Byte range in the file (empty at offset 0 when no place applies).
    pub span: Range<usize>,
    /// 1-based line of `span.start`.
    pub line: usize,
    /// 1-based column (in characters) of `span.start`.
    pub col: usize,
    /// What is wrong.
    pub message: String,
}

/// All problems found in an experiment file.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, thiserror::Error)]
pub struct ExperimentErrors(pub Vec<ExperimentError>);

impl fmt::Display for ExperimentErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (k, e) in self.0.iter().enumerate() {
            if k > 0 {
                writeln!(f)?;
            }
            write!(f, "{}:{}: {}", e.line, e.col, e.message)?;
        }
        Ok(())
    }
}

fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let before = &src[..src.floor_char_boundary(offset.min(src.len()))];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// The span of the value at a dotted key path (e.g. `plant.hold.drag`), if it is written in `src`.
fn value_span(src: &str, path: &[&str]) -> Option<Range<usize>> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(src).ok()?;
    let mut table = root.get_ref();
    let mut span = None;
    for (k, key) in path.iter().enumerate() {
        let (_, v) = table.iter().find(|(name, _)| name.get_ref() == key)?;
        span = Some(v.span());
        if k + 1 < path.len() {
            match v.get_ref() {
                DeValue::Table(t) => table = t,
                _ => return None,
            }
        }
    }
    span
}

fn located(src: &str, span: Range<usize>, message: impl Into<String>) -> ExperimentError {
    let (line, col) = line_col(src, span.start);
    ExperimentError {
        span,
        line,
        col,
        message: message.into(),
    }
}

/// A named group of physical neurons of the image (for rasters and `spikes.csv`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PopulationDesc {
    /// Population name (`G`, `F`, `Dp`, ...).
    pub name: String,
    /// Physical neurons in index order.
    pub neurons: Vec<u8>,
}

/// What an experiment may name: the image's populations, input routes and output taps.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImageDescription {
    /// Populations.
    #[serde(default)]
    pub populations: Vec<PopulationDesc>,
    /// Sensor routes (the first one is the feedback the metrics use).
    #[serde(default)]
    pub sensors: Vec<SensorSpec>,
    /// Command routes.
    #[serde(default)]
    pub commands: Vec<CommandSpec>,
    /// Motor taps (the first one drives motor 0).
    #[serde(default)]
    pub motors: Vec<MotorSpec>,
}

impl ImageDescription {
    /// Distinct physical neurons over all populations.
    pub fn neurons_used(&self) -> usize {
        let mut seen = [false; 256];
        for n in self.populations.iter().flat_map(|p| &p.neurons) {
            seen[usize::from(*n)] = true;
        }
        seen.iter().filter(|&&s| s).count()
    }

    /// The command with this name.
    pub fn command(&self, name: &str) -> Option<&CommandSpec> {
        self.commands.iter().find(|c| c.name == name)
    }
}

/// What an event does.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub enum Action {
    /// Set an indexed command to a value.
    Set {
        /// Command name.
        command: String,
        /// Value index.
        value: usize,
    },
    /// Switch a command off.
    Off {
        /// Command name.
        command: String,
    },
    /// Switch a one-valued command on or off.
    Switch {
        /// Command name.
        command: String,
        /// On (value 0) or off.
        on: bool,
    },
    /// Hold the robot back.
    Hold {
        /// How long (ramps included).
        length: Time,
    },
    /// Enable or freeze on-chip learning.
    Learning(bool),
    /// A named window whose metrics are reported.
    Probe {
        /// Probe name.
        name: String,
        /// Window length.
        length: Time,
    },
}

/// One scheduled event.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Event {
    /// When (takes effect at the first loop tick at or after it).
    pub at: Time,
    /// What.
    pub action: Action,
    /// Where in the file (the event's table).
    #[serde(skip)]
    pub span: Range<usize>,
    /// Where the command name is (for `set`, `off`, `switch`).
    #[serde(skip)]
    pub name_span: Option<Range<usize>>,
    /// Where the value is (for `set`).
    #[serde(skip)]
    pub value_span: Option<Range<usize>>,
}

/// A parsed, self-consistent experiment.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Experiment {
    /// Simulated length.
    pub duration: Time,
    /// Chip instance seed.
    pub chip_seed: u64,
    /// Plant noise seed.
    pub plant_seed: u64,
    /// The command whose value is the goal bin.
    pub goal: String,
    /// Plant parameters.
    pub plant: PlantConfig,
    /// Metric parameters.
    pub metrics: MetricsConfig,
    /// The schedule, in time order.
    pub events: Vec<Event>,
    /// Span of the `goal` key's value, if given (for [`Experiment::check`]).
    #[serde(skip)]
    goal_span: Option<Range<usize>>,
    /// The source text the spans refer to.
    #[serde(skip)]
    source: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    duration: Spanned<Time>,
    #[serde(default)]
    chip_seed: u64,
    #[serde(default)]
    plant_seed: u64,
    #[serde(default)]
    goal: Option<Spanned<String>>,
    #[serde(default)]
    plant: PlantConfig,
    #[serde(default)]
    metrics: MetricsConfig,
    #[serde(default, rename = "event")]
    events: Vec<Spanned<RawEvent>>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEvent {
    at: Spanned<Time>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    set: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    value: Option<Spanned<i64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    off: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    switch: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    on: Option<Spanned<bool>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    hold: Option<Spanned<Time>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    learning: Option<Spanned<bool>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    probe: Option<Spanned<String>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    length: Option<Spanned<Time>>,
}

impl RawEvent {
    fn at(at: Time) -> RawEvent {
        RawEvent {
            at: Spanned::new(0..0, at),
            set: None,
            value: None,
            off: None,
            switch: None,
            on: None,
            hold: None,
            learning: None,
            probe: None,
            length: None,
        }
    }

    /// Turns the optional keys into one action; `Err((span, message))` otherwise.
    fn action(self, whole: Range<usize>) -> Result<Action, (Range<usize>, String)> {
        let actions = [
            self.set.is_some(),
            self.off.is_some(),
            self.switch.is_some(),
            self.hold.is_some(),
            self.learning.is_some(),
            self.probe.is_some(),
        ];
        let n = actions.iter().filter(|&&a| a).count();
        if n != 1 {
            let what = if n == 0 {
                "has no action"
            } else {
                "has more than one action"
            };
            return Err((
                whole,
                format!(
                    "event {what}: give exactly one of set, off, switch, hold, learning, probe"
                ),
            ));
        }
        let need = |key: &str, for_: &str| (whole.clone(), format!("`{for_}` needs `{key}`"));
        let forbid = |span: Range<usize>, key: &str, for_: &str| {
            (span, format!("`{key}` does not apply to `{for_}`"))
        };
        if let Some(c) = self.set {
            if let Some(on) = self.on {
                return Err(forbid(on.span(), "on", "set"));
            }
            let v = self.value.ok_or_else(|| need("value", "set"))?;
            let value = usize::try_from(*v.get_ref())
                .map_err(|_| (v.span(), "value must be >= 0".to_string()))?;
            return Ok(Action::Set {
                command: c.into_inner(),
                value,
            });
        }
        if let Some(v) = &self.value {
            return Err((v.span(), "`value` only applies to `set`".into()));
        }
        if let Some(c) = self.switch {
            let on = self.on.ok_or_else(|| need("on", "switch"))?;
            return Ok(Action::Switch {
                command: c.into_inner(),
                on: on.into_inner(),
            });
        }
        if let Some(on) = &self.on {
            return Err((on.span(), "`on` only applies to `switch`".into()));
        }
        if let Some(p) = self.probe {
            let length = self.length.ok_or_else(|| need("length", "probe"))?;
            return Ok(Action::Probe {
                name: p.into_inner(),
                length: length.into_inner(),
            });
        }
        if let Some(l) = &self.length {
            return Err((l.span(), "`length` only applies to `probe`".into()));
        }
        if let Some(c) = self.off {
            return Ok(Action::Off {
                command: c.into_inner(),
            });
        }
        if let Some(h) = self.hold {
            return Ok(Action::Hold {
                length: h.into_inner(),
            });
        }
        match self.learning {
            Some(l) => Ok(Action::Learning(l.into_inner())),
            None => Err(need("an action", "event")),
        }
    }
}

impl Experiment {
    /// Parses and checks an experiment file's text on its own (no image needed).
    pub fn parse(src: &str) -> Result<Experiment, ExperimentErrors> {
        let raw: RawExperiment = toml::from_str(src).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            ExperimentErrors(vec![located(src, span, e.message().to_string())])
        })?;
        let mut errors = Vec::new();
        let duration = *raw.duration.get_ref();
        if duration.us() == 0 {
            errors.push(located(src, raw.duration.span(), "duration must be > 0"));
        }
        for (field, problem) in raw.plant.problems() {
            let path: Vec<&str> = std::iter::once("plant").chain(field.split('.')).collect();
            let span = value_span(src, &path).unwrap_or(0..0);
            errors.push(located(src, span, format!("plant.{field}: {problem}")));
        }
        let mut events = Vec::new();
        let mut last: Option<(Time, Range<usize>)> = None;
        for ev in raw.events {
            let whole = ev.span();
            let ev = ev.into_inner();
            let at = *ev.at.get_ref();
            let at_span = ev.at.span();
            if let Some((prev, _)) = &last
                && at < *prev
            {
                errors.push(located(src, at_span.clone(), format!("event at {at} comes before the previous event at {prev}: events must be in time order")));
            }
            if at >= duration {
                errors.push(located(
                    src,
                    at_span.clone(),
                    format!("event at {at} is past the end of the experiment ({duration})"),
                ));
            }
            let name_span = [&ev.set, &ev.off, &ev.switch]
                .into_iter()
                .flatten()
                .map(|n| n.span())
                .next();
            let value_span = ev.value.as_ref().map(|v| v.span());
            let window = ev
                .hold
                .as_ref()
                .or(ev.length.as_ref())
                .map(|l| (*l.get_ref(), l.span()));
            match ev.action(whole.clone()) {
                Ok(action) => {
                    if let Some((len, span)) = window {
                        if len.us() == 0 {
                            errors.push(located(src, span, "length must be > 0"));
                        } else if at.us() + len.us() > duration.us() {
                            errors.push(located(src, span, format!("window {at} + {len} ends past the end of the experiment ({duration})")));
                        }
                    }
                    events.push(Event {
                        at,
                        action,
                        span: whole,
                        name_span,
                        value_span,
                    });
                }
                Err((span, msg)) => errors.push(located(src, span, msg)),
            }
            last = Some((at, at_span));
        }
        if !errors.is_empty() {
            return Err(ExperimentErrors(errors));
        }
        let (goal, goal_span) = match raw.goal {
            Some(g) => (g.get_ref().clone(), Some(g.span())),
            None => ("goal".to_string(), None),
        };
        Ok(Experiment {
            duration,
            chip_seed: raw.chip_seed,
            plant_seed: raw.plant_seed,
            goal,
            plant: raw.plant,
            metrics: raw.metrics,
            events,
            goal_span,
            source: src.to_string(),
        })
    }

    /// Checks every name and value against the image, before anything runs.
    pub fn check(&self, image: &ImageDescription) -> Result<(), ExperimentErrors> {
        let src = &self.source;
        let mut errors = Vec::new();
        let names = image
            .commands
            .iter()
            .map(|c| format!("`{}`", c.name))
            .collect::<Vec<_>>()
            .join(", ");
        let known = if names.is_empty() {
            "the image has no commands".to_string()
        } else {
            format!("the image has {names}")
        };
        if image.sensors.is_empty() {
            errors.push(located(
                src,
                0..0,
                "the image has no sensor route: nothing feeds the gyro to the chip",
            ));
        }
        if image.motors.is_empty() {
            errors.push(located(
                src,
                0..0,
                "the image has no motor tap: nothing drives the robot",
            ));
        }
        let goal_cmd = image.command(&self.goal);
        let uses_goal = self
            .events
            .iter()
            .any(|e| matches!(&e.action, Action::Set { command, .. } if *command == self.goal));
        if goal_cmd.is_none() && (uses_goal || self.goal_span.is_some()) {
            let span = self.goal_span.clone().unwrap_or(0..0);
            errors.push(located(
                src,
                span,
                format!("goal command `{}` is not in the image ({known})", self.goal),
            ));
        }
        if let (Some(g), Some(s)) = (goal_cmd, image.sensors.first())
            && g.values.len() != s.bins()
        {
            let span = self.goal_span.clone().unwrap_or(0..0);
            errors.push(located(
                src,
                span,
                format!(
                    "goal command `{}` has {} values but sensor `{}` has {} bins",
                    g.name,
                    g.values.len(),
                    s.name,
                    s.bins()
                ),
            ));
        }
        for e in &self.events {
            let (name, value) = match &e.action {
                Action::Set { command, value } => (command, Some(*value)),
                Action::Off { command } => (command, None),
                Action::Switch { command, .. } => (command, Some(0)),
                _ => continue,
            };
            match image.command(name) {
                None => errors.push(located(
                    src,
                    e.name_span.clone().unwrap_or(e.span.clone()),
                    format!("unknown command `{name}` ({known})"),
                )),
                Some(c) => {
                    if let Some(v) = value.filter(|&v| v >= c.values.len()) {
                        errors.push(located(
                            src,
                            e.value_span.clone().unwrap_or(e.span.clone()),
                            format!(
                                "command `{name}` has values 0..={}, got {v}",
                                c.values.len() - 1
                            ),
                        ));
                    }
                    if matches!(e.action, Action::Switch { .. }) && c.values.len() != 1 {
                        errors.push(located(src, e.name_span.clone().unwrap_or(e.span.clone()), format!("`switch` needs a one-valued command; `{name}` has {} values (use `set`)", c.values.len())));
                    }
                }
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(ExperimentErrors(errors))
        }
    }

    /// The experiment as TOML text that [`Experiment::parse`] reads back to the same experiment.
    pub fn to_toml(&self) -> String {
        #[derive(Serialize)]
        struct Out<'a> {
            duration: Time,
            chip_seed: u64,
            plant_seed: u64,
            goal: &'a str,
            plant: &'a PlantConfig,
            metrics: &'a MetricsConfig,
            event: Vec<RawEvent>,
        }
        let sp = |v| Spanned::new(0..0, v);
        let event = self
            .events
            .iter()
            .map(|e| {
                let mut r = RawEvent::at(e.at);
                match &e.action {
                    Action::Set { command, value } => {
                        r.set = Some(Spanned::new(0..0, command.clone()));
                        r.value = Some(Spanned::new(0..0, *value as i64));
                    }
                    Action::Off { command } => r.off = Some(Spanned::new(0..0, command.clone())),
                    Action::Switch { command, on } => {
                        r.switch = Some(Spanned::new(0..0, command.clone()));
                        r.on = Some(Spanned::new(0..0, *on));
                    }
                    Action::Hold { length } => r.hold = Some(sp(*length)),
                    Action::Learning(on) => r.learning = Some(Spanned::new(0..0, *on)),
                    Action::Probe { name, length } => {
                        r.probe = Some(Spanned::new(0..0, name.clone()));
                        r.length = Some(sp(*length));
                    }
                }
                r
            })
            .collect();
        let out = Out {
            duration: self.duration,
            chip_seed: self.chip_seed,
            plant_seed: self.plant_seed,
            goal: &self.goal,
            plant: &self.plant,
            metrics: &self.metrics,
            event,
        };
        // Serialising plain structs of strings, numbers and tables cannot fail.
        toml::to_string(&out).unwrap_or_default()
    }

    /// Events at or before `t_us` not yet consumed from index `next` (advances `next`).
    pub fn due(&self, next: &mut usize, t_us: u64) -> &[Event] {
        let start = *next;
        while *next < self.events.len() && self.events[*next].at.us() <= t_us {
            *next += 1;
        }
        &self.events[start..*next]
    }
}
