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

use crate::interface::{CommandBinding, MotorSpec, SensorBinding};
use crate::metrics::MetricsConfig;
use crate::plant::{PlantConfig, Time};

pub use runner::{
    HoldBack, OPEN_LOOP_TICK_US, OutputError, Progress, RunEnd, RunError, RunFiles, RunOutput,
    Runner, write_outputs,
};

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
    /// Hints at the fix (rendered as `help:` lines).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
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
            for n in &e.notes {
                write!(f, "\n    help: {n}")?;
            }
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
        notes: Vec::new(),
    }
}

impl ExperimentError {
    /// Adds a hint at the fix.
    fn with_note(mut self, note: impl Into<String>) -> Self {
        self.notes.push(note.into());
        self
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
    pub sensors: Vec<SensorBinding>,
    /// Command routes.
    #[serde(default)]
    pub commands: Vec<CommandBinding>,
    /// Motor taps (the first one drives motor 0).
    #[serde(default)]
    pub motors: Vec<MotorSpec>,
}

impl ImageDescription {
    /// Distinct physical neurons over all populations.
    pub fn neurons_used(&self) -> usize {
        let mut seen = [false; snn_rolls::NEURONS];
        for n in self.populations.iter().flat_map(|p| &p.neurons) {
            seen[usize::from(*n)] = true;
        }
        seen.iter().filter(|&&s| s).count()
    }

    /// The command with this name.
    pub fn command(&self, name: &str) -> Option<&CommandBinding> {
        self.commands.iter().find(|c| c.name == name)
    }

    /// True if a run of this image is open loop: it has no sensor route, so there is no plant;
    /// the schedule's events drive the commands and any motor tap's output is only recorded.
    pub fn open_loop(&self) -> bool {
        self.sensors.is_empty()
    }
}

/// Top-level keys that describe the robot, so that an open-loop run (no plant) refuses them.
const ROBOT_KEYS: [&str; 4] = ["plant_seed", "goal", "plant", "metrics"];

/// The spans of the top-level keys of `src` among `keys`, in file order.
fn top_key_spans(src: &str, keys: &[&str]) -> Vec<(String, Range<usize>)> {
    let Ok(root) = toml::de::DeTable::parse(src) else {
        return Vec::new();
    };
    let mut found: Vec<(String, Range<usize>)> = root
        .get_ref()
        .iter()
        .filter(|(k, _)| keys.contains(&k.get_ref().as_ref()))
        .map(|(k, _)| (k.get_ref().to_string(), k.span()))
        .collect();
    found.sort_by_key(|(_, span)| span.start);
    found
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
    /// Where the command name is (for `set`, `off`, `switch`, `probe`; the length of `hold`).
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
    /// The robot's keys written in the file, with their spans (an open-loop run refuses them).
    #[serde(skip)]
    robot_keys: Vec<(String, Range<usize>)>,
    /// The source text the spans refer to.
    #[serde(skip)]
    source: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawExperiment {
    #[serde(default)]
    duration: Option<Spanned<Time>>,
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
    #[serde(default, skip_serializing_if = "Option::is_none")]
    at: Option<Spanned<Time>>,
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
            at: Some(Spanned::new(0..0, at)),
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

    /// Turns the optional keys into one action, or every problem with them as `(span, message)`.
    fn action(self, whole: Range<usize>) -> Result<Action, Vec<(Range<usize>, String)>> {
        let actions = [
            ("set", self.set.is_some()),
            ("off", self.off.is_some()),
            ("switch", self.switch.is_some()),
            ("hold", self.hold.is_some()),
            ("learning", self.learning.is_some()),
            ("probe", self.probe.is_some()),
        ];
        let given: Vec<&str> = actions.iter().filter(|a| a.1).map(|a| a.0).collect();
        if given.len() != 1 {
            let what = if given.is_empty() {
                "has no action".to_string()
            } else {
                format!("has more than one action ({})", given.join(", "))
            };
            return Err(vec![(
                whole,
                format!(
                    "event {what}: give exactly one of set, off, switch, hold, learning, probe"
                ),
            )]);
        }
        let action = given[0];
        let mut problems = Vec::new();
        // Each companion key belongs to one action: required there, an error anywhere else.
        let companions = [
            ("value", "set", self.value.as_ref().map(|v| v.span())),
            ("on", "switch", self.on.as_ref().map(|v| v.span())),
            ("length", "probe", self.length.as_ref().map(|v| v.span())),
        ];
        for (key, owner, span) in companions {
            match span {
                None if owner == action => {
                    problems.push((whole.clone(), format!("`{owner}` needs `{key}`")));
                }
                Some(span) if owner != action => {
                    problems.push((span, format!("`{key}` only applies to `{owner}`")));
                }
                _ => {}
            }
        }
        let mut value = 0;
        if let Some(v) = &self.value
            && action == "set"
        {
            match usize::try_from(*v.get_ref()) {
                Ok(x) => value = x,
                Err(_) => problems.push((v.span(), "value must be >= 0".to_string())),
            }
        }
        if !problems.is_empty() {
            return Err(problems);
        }
        let name = |n: Option<Spanned<String>>| n.map(Spanned::into_inner).unwrap_or_default();
        Ok(match action {
            "set" => Action::Set {
                command: name(self.set),
                value,
            },
            "off" => Action::Off {
                command: name(self.off),
            },
            "switch" => Action::Switch {
                command: name(self.switch),
                on: self.on.is_some_and(Spanned::into_inner),
            },
            "hold" => Action::Hold {
                length: self.hold.map(Spanned::into_inner).unwrap_or_default(),
            },
            "learning" => Action::Learning(self.learning.is_some_and(Spanned::into_inner)),
            _ => Action::Probe {
                name: name(self.probe),
                length: self.length.map(Spanned::into_inner).unwrap_or_default(),
            },
        })
    }
}

/// Deserialisation errors reported before giving up on a file (each costs one more pass).
const MAX_DESERIALIZE_ERRORS: usize = 50;

/// True if `pos` is inside `span` (an empty span at `pos` counts).
fn within(span: &Range<usize>, pos: usize) -> bool {
    span.start <= pos && pos < span.end.max(span.start + 1)
}

/// True if `pos` is inside `v` or any key or value nested in it.
fn covers(v: &Spanned<toml::de::DeValue<'_>>, pos: usize) -> bool {
    use toml::de::DeValue;
    within(&v.span(), pos)
        || match v.get_ref() {
            DeValue::Table(t) => t
                .iter()
                .any(|(k, v)| within(&k.span(), pos) || covers(v, pos)),
            DeValue::Array(a) => a.iter().any(|v| covers(v, pos)),
            _ => false,
        }
}

/// One step of a path into the document.
#[derive(Debug, PartialEq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// Takes the innermost entry at `pos` out of `table` so that deserialising again finds the next
/// mistake: a key is removed (its field takes its default), an array element that is not a
/// table becomes an empty table (indices stay those of the file). Returns the entry's path.
fn remove_at(table: &mut toml::de::DeTable<'_>, pos: usize) -> Option<Vec<Seg>> {
    use toml::de::{DeTable, DeValue};
    let name = table
        .iter()
        .find(|(k, v)| within(&k.span(), pos) || covers(v, pos))
        .map(|(k, _)| k.get_ref().to_string())?;
    let mut path = vec![Seg::Key(name.clone())];
    let v = table.get_mut(name.as_str())?;
    match v.get_mut() {
        DeValue::Table(t) => {
            if let Some(rest) = remove_at(t, pos) {
                path.extend(rest);
                return Some(path);
            }
        }
        DeValue::Array(a) => {
            if let Some(i) = a.iter().position(|e| covers(e, pos)) {
                path.push(Seg::Index(i));
                let e = &mut a.as_mut()[i];
                if let DeValue::Table(t) = e.get_mut()
                    && let Some(rest) = remove_at(t, pos)
                {
                    path.extend(rest);
                    return Some(path);
                }
                *e = Spanned::new(e.span(), DeValue::Table(DeTable::new()));
                return Some(path);
            }
        }
        _ => {}
    }
    table.remove(name.as_str());
    Some(path)
}

/// Deserialises the file, collecting every independent mistake: after each error the entry at
/// fault is taken out and the rest is read again. Returns the raw experiment (if the TOML itself
/// parsed) and the paths taken out.
fn deserialize_all(
    src: &str,
    errors: &mut Vec<ExperimentError>,
) -> Option<(RawExperiment, Vec<Vec<Seg>>)> {
    use serde::de::IntoDeserializer;
    let mut doc = match toml::de::DeTable::parse(src) {
        Ok(doc) => doc,
        Err(e) => {
            let span = e.span().unwrap_or(0..0);
            errors.push(located(src, span, e.message().trim().to_string()));
            return None;
        }
    };
    let mut removed = Vec::new();
    for _ in 0..MAX_DESERIALIZE_ERRORS {
        match RawExperiment::deserialize(doc.clone().into_deserializer()) {
            Ok(raw) => return Some((raw, removed)),
            Err(e) => {
                let span = e.span();
                // serde names the Rust type it expected; the file has tables.
                let mut message = e.message().trim().to_string();
                for (rust, toml) in [
                    ("struct RawEvent", "an event table"),
                    ("struct PlantConfig", "a table"),
                    ("struct HoldConfig", "a table"),
                    ("struct MetricsConfig", "a table"),
                ] {
                    message = message.replace(rust, toml);
                }
                errors.push(located(src, span.clone().unwrap_or(0..0), message));
                // Without a place, or if nothing can be taken out, later errors would repeat it.
                let path = span.and_then(|s| remove_at(doc.get_mut(), s.start))?;
                removed.push(path);
            }
        }
    }
    None
}

impl Experiment {
    /// Parses and checks an experiment file's text on its own (no image needed). Every
    /// independent mistake is reported, in file order within each kind.
    pub fn parse(src: &str) -> Result<Experiment, ExperimentErrors> {
        let mut errors = Vec::new();
        let Some((raw, removed)) = deserialize_all(src, &mut errors) else {
            errors.sort_by_key(|e| e.span.start);
            return Err(ExperimentErrors(errors));
        };
        let taken = |top: &str| {
            removed
                .iter()
                .any(|p| p.first() == Some(&Seg::Key(top.into())) && p.len() == 1)
        };
        let broken_event = |i: usize| {
            removed.iter().any(|p| {
                p.first() == Some(&Seg::Key("event".into())) && p.get(1) == Some(&Seg::Index(i))
            })
        };
        let duration = match &raw.duration {
            Some(d) => {
                if d.get_ref().us() == 0 {
                    errors.push(located(src, d.span(), "duration must be > 0"));
                }
                Some(*d.get_ref())
            }
            None if taken("duration") => None,
            None => {
                errors.push(
                    located(
                        src,
                        0..0,
                        "missing `duration`: how long the experiment runs",
                    )
                    .with_note("add e.g. `duration = \"40 s\"` at the top of the file"),
                );
                None
            }
        };
        let plant_problems = raw.plant.problems();
        for (field, problem) in &plant_problems {
            let path: Vec<&str> = std::iter::once("plant").chain(field.split('.')).collect();
            let span = value_span(src, &path).unwrap_or(0..0);
            errors.push(located(src, span, format!("plant.{field}: {problem}")));
        }
        let period = raw.plant.sample_period;
        if let (Some(d), Some(dspan)) = (duration, raw.duration.as_ref().map(|d| d.span()))
            && plant_problems.is_empty()
            && period > d
        {
            let span = value_span(src, &["plant", "sample_period"]).unwrap_or(dspan);
            errors.push(located(
                src,
                span,
                format!(
                    "plant.sample_period ({period}) is longer than the experiment ({d}): \
                     the run would take no gyro sample"
                ),
            ));
        }
        let mut events = Vec::new();
        let mut last: Option<Time> = None;
        // The latest-ending hold so far: (end, start, line).
        let mut hold_end: Option<(Time, Time, usize)> = None;
        let mut probes: Vec<(String, usize)> = Vec::new();
        for (i, ev) in raw.events.into_iter().enumerate() {
            if broken_event(i) {
                continue;
            }
            let whole = ev.span();
            let ev = ev.into_inner();
            let Some(at_raw) = ev.at.clone() else {
                errors.push(located(
                    src,
                    whole,
                    "event needs `at`: the time it takes effect",
                ));
                continue;
            };
            let at = *at_raw.get_ref();
            let at_span = at_raw.span();
            if let Some(prev) = last
                && at < prev
            {
                errors.push(located(src, at_span.clone(), format!("event at {at} comes before the previous event at {prev}: events must be in time order")));
            }
            if let Some(d) = duration
                && at >= d
            {
                errors.push(located(
                    src,
                    at_span.clone(),
                    format!("event at {at} is past the end of the experiment ({d})"),
                ));
            }
            let name_span = [&ev.set, &ev.off, &ev.switch, &ev.probe]
                .into_iter()
                .flatten()
                .map(|n| n.span())
                .next()
                .or(ev.hold.as_ref().map(|h| h.span()));
            let value_span = ev.value.as_ref().map(|v| v.span());
            let window = ev
                .hold
                .as_ref()
                .or(ev.length.as_ref())
                .map(|l| (*l.get_ref(), l.span()));
            match ev.action(whole.clone()) {
                Ok(action) => {
                    if let Some((len, span)) = &window {
                        if len.us() == 0 {
                            errors.push(located(src, span.clone(), "length must be > 0"));
                        } else if let Some(d) = duration
                            && at.us() + len.us() > d.us()
                        {
                            errors.push(located(
                                src,
                                span.clone(),
                                format!(
                                    "window {at} + {len} ends past the end of the experiment ({d})"
                                ),
                            ));
                        }
                    }
                    let line = line_col(src, whole.start).0;
                    if let (Action::Hold { .. }, Some((len, span))) = (&action, &window) {
                        if let Some((end, start, l)) = hold_end
                            && at < end
                        {
                            errors.push(located(
                                src,
                                span.clone(),
                                format!(
                                    "hold at {at} overlaps the hold from {start} to {end} (line {l}): holds must not overlap"
                                ),
                            ).with_note("write one longer hold, or start this one at or after the other's end"));
                        }
                        let end = Time(at.us() + len.us());
                        if hold_end.is_none_or(|(e, _, _)| end > e) {
                            hold_end = Some((end, at, line));
                        }
                    }
                    if let Action::Probe { name, .. } = &action {
                        if let Some((_, l)) = probes.iter().find(|(n, _)| n == name) {
                            errors.push(located(
                                src,
                                name_span.clone().unwrap_or(whole.clone()),
                                format!("probe `{name}` is already used at line {l}: each probe needs its own name (summary.json reports probes by name)"),
                            ));
                        } else {
                            probes.push((name.clone(), line));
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
                Err(problems) => errors.extend(
                    problems
                        .into_iter()
                        .map(|(span, msg)| located(src, span, msg)),
                ),
            }
            last = Some(at);
        }
        let Some(duration) = duration.filter(|_| errors.is_empty()) else {
            errors.sort_by_key(|e| e.span.start);
            return Err(ExperimentErrors(errors));
        };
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
            robot_keys: top_key_spans(src, &ROBOT_KEYS),
            source: src.to_string(),
        })
    }

    /// The plant seed with another value (`--plant-seed`), as if the file had said so.
    pub fn set_plant_seed(&mut self, seed: u64) {
        self.plant_seed = seed;
        if !self.robot_keys.iter().any(|(k, _)| k == "plant_seed") {
            self.robot_keys.push(("plant_seed".into(), 0..0));
        }
    }

    /// The problems of running this experiment open loop: every robot key or hold it has.
    fn open_loop_errors(&self, errors: &mut Vec<ExperimentError>) {
        let src = &self.source;
        let why = "the image has no sensor route, so the run is open loop: there is no robot";
        let fix = "remove it, or add a sensor route and a motor tap to the .snn source to run \
                   in closed loop";
        for (key, span) in &self.robot_keys {
            let what = match key.as_str() {
                "plant" => "`[plant]` sets the simulated robot".to_string(),
                "metrics" => "`[metrics]` sets how the gyro is scored".to_string(),
                "goal" => "`goal` names the command the gyro is scored against".to_string(),
                "plant_seed" if span.is_empty() => {
                    "`--plant-seed` seeds the robot's noise".to_string()
                }
                _ => "`plant_seed` seeds the robot's noise".to_string(),
            };
            errors.push(located(src, span.clone(), format!("{what}, but {why}")).with_note(fix));
        }
        for e in &self.events {
            if matches!(e.action, Action::Hold { .. }) {
                let span = e.name_span.clone().unwrap_or(e.span.clone());
                errors.push(
                    located(src, span, format!("`hold` holds the robot back, but {why}"))
                        .with_note(
                            "remove the event, or run an image with a sensor route and a motor tap",
                        ),
                );
            }
        }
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
        if image.open_loop() {
            self.open_loop_errors(&mut errors);
        } else {
            self.closed_loop_errors(image, &known, &mut errors);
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
        if image.open_loop() {
            // Nothing at 0..0 comes first here: report in file order.
            errors.sort_by_key(|e| e.span.start);
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(ExperimentErrors(errors))
        }
    }

    /// The problems of running this experiment in closed loop on `image` (it has a sensor).
    fn closed_loop_errors(
        &self,
        image: &ImageDescription,
        known: &str,
        errors: &mut Vec<ExperimentError>,
    ) {
        let src = &self.source;
        if image.motors.is_empty() {
            let sensor = &image.sensors[0].name;
            errors.push(
                located(
                    src,
                    0..0,
                    format!(
                        "the image has sensor route `{sensor}` but no motor tap: nothing drives \
                         the robot, and without a robot nothing feeds the sensor"
                    ),
                )
                .with_note(
                    "for a closed-loop run declare a motor tap in the .snn source, e.g. \
                     `motor wheel = count(Mr, 100 ms) * 0.625 clamp 0 .. 100;`",
                )
                .with_note(format!(
                    "for an open-loop run (no robot) remove the sensor route `{sensor}`"
                )),
            );
        }
        let goal_cmd = image.command(&self.goal);
        // Without its goal command a run has no goal: no steps and no metrics, so the default
        // name must exist too.
        if goal_cmd.is_none() {
            let e = match &self.goal_span {
                Some(span) => located(
                    src,
                    span.clone(),
                    format!("goal command `{}` is not in the image ({known})", self.goal),
                ),
                None => located(
                    src,
                    0..0,
                    format!(
                        "no goal command: the file has no `goal` key and the image has no command \
                         named `goal` ({known})"
                    ),
                ),
            };
            errors.push(e.with_note(
                "`goal = \"NAME\"` at the top of the file selects the command whose value is the goal bin",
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
    }

    /// The experiment as TOML text that [`Experiment::parse`] reads back to the same experiment.
    pub fn to_toml(&self) -> String {
        #[derive(Serialize)]
        struct Out<'a> {
            duration: Time,
            chip_seed: u64,
            #[serde(skip_serializing_if = "Option::is_none")]
            plant_seed: Option<u64>,
            #[serde(skip_serializing_if = "Option::is_none")]
            goal: Option<&'a str>,
            #[serde(skip_serializing_if = "Option::is_none")]
            plant: Option<&'a PlantConfig>,
            #[serde(skip_serializing_if = "Option::is_none")]
            metrics: Option<&'a MetricsConfig>,
            event: Vec<RawEvent>,
        }
        // A file without robot keys (an open-loop one) stays without them.
        let robot = !self.robot_keys.is_empty();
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
            plant_seed: robot.then_some(self.plant_seed),
            goal: robot.then_some(self.goal.as_str()),
            plant: robot.then_some(&self.plant),
            metrics: robot.then_some(&self.metrics),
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
