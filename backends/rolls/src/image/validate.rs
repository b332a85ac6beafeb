//! [`ChipImage::validate`]: the invariants of an image, and [`ImageError`], which names the
//! item at fault ([`ImageItem`]) and what is wrong with it ([`ImageProblem`]) as data.

use super::{
    ChipImage, CommandKind, FORMAT_VERSION, LTP_MASK, LatchMatrix, Route, RouteSource, STP_MASK,
    SensorSpec, Tap, limits,
};
use crate::aer::AerWordError;
use crate::bias::{self, BIAS_COUNT};
use crate::spec::{self, NEURONS};

/// A violated image invariant: which item and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{item}: {problem}")]
pub struct ImageError {
    /// Which item.
    pub item: ImageItem,
    /// What is wrong.
    pub problem: ImageProblem,
}

/// The two latch arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LatchArray {
    /// The non-plastic array.
    Stp,
    /// The plastic array.
    Ltp,
}

/// The item of an image an [`ImageError`] is about; it displays as a readable path such as
/// `routes[3]` or `taps[0] (left)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ImageItem {
    /// The schema version, `meta.format_version`.
    FormatVersion,
    /// The bias list as a whole.
    Biases,
    /// The bias at this index of the list.
    Bias(usize),
    /// The neuron list as a whole.
    Neurons,
    /// One cell of a latch array.
    Latch {
        /// Which array.
        array: LatchArray,
        /// Post-synaptic neuron.
        post: u8,
        /// Pre-synaptic row.
        pre: u8,
    },
    /// The population at this index of `meta.populations`.
    Population {
        /// Index.
        index: usize,
        /// Its name.
        name: String,
    },
    /// The sensor list as a whole.
    Sensors,
    /// The command list as a whole.
    Commands,
    /// The route list as a whole.
    Routes,
    /// The tap list as a whole.
    Taps,
    /// The sensor at this index.
    Sensor {
        /// Index.
        index: usize,
        /// Its name.
        name: String,
    },
    /// The command at this index.
    Command {
        /// Index.
        index: usize,
        /// Its name.
        name: String,
    },
    /// The route at this index.
    Route(usize),
    /// The tap at this index.
    Tap {
        /// Index.
        index: usize,
        /// Its motor.
        motor: String,
    },
    /// Word `index` of the image's programming stream.
    AerWord(usize),
    /// The image as a whole (its encoding).
    Image,
}

impl std::fmt::Display for ImageItem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ImageItem::FormatVersion => f.write_str("meta.format_version"),
            ImageItem::Biases => f.write_str("biases"),
            ImageItem::Bias(i) => write!(f, "biases[{i}]"),
            ImageItem::Neurons => f.write_str("neurons"),
            ImageItem::Latch { array, post, pre } => {
                let name = match array {
                    LatchArray::Stp => "stp",
                    LatchArray::Ltp => "ltp",
                };
                write!(f, "{name}[post {post}][pre {pre}]")
            }
            ImageItem::Population { index, name } => {
                write!(f, "meta.populations[{index}] ({name})")
            }
            ImageItem::Sensors => f.write_str("sensors"),
            ImageItem::Commands => f.write_str("commands"),
            ImageItem::Routes => f.write_str("routes"),
            ImageItem::Taps => f.write_str("taps"),
            ImageItem::Sensor { index, name } => write!(f, "sensors[{index}] ({name})"),
            ImageItem::Command { index, name } => write!(f, "commands[{index}] ({name})"),
            ImageItem::Route(i) => write!(f, "routes[{i}]"),
            ImageItem::Tap { index, motor } => write!(f, "taps[{index}] ({motor})"),
            ImageItem::AerWord(i) => write!(f, "aer[{i}]"),
            ImageItem::Image => f.write_str("image"),
        }
    }
}

/// What is wrong with an item of an image.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ImageProblem {
    /// The schema version is not [`FORMAT_VERSION`].
    #[error("version {0} is not {FORMAT_VERSION}")]
    FormatVersion(u16),
    /// A list has the wrong length.
    #[error("{found} {what}, expected {expected}")]
    Count {
        /// `biases` or `neurons`.
        what: &'static str,
        /// Its length.
        found: usize,
        /// The length it must have.
        expected: usize,
    },
    /// A bias's id is not its index.
    #[error("id {0} out of order")]
    BiasOutOfOrder(u8),
    /// A requested bias current is negative or not finite.
    #[error("current {0} A is not physical")]
    NotPhysical(f64),
    /// A bias code outside the bias's range.
    #[error("code coarse {coarse} fine {fine} is not valid for {name}")]
    BiasCode {
        /// Coarse index.
        coarse: u8,
        /// Fine value.
        fine: u8,
        /// Name of the bias.
        name: &'static str,
    },
    /// A latch cell with bits outside its array's mask.
    #[error("latch bits {bits:#04x} outside {mask:#04x}")]
    LatchBits {
        /// The cell's bits.
        bits: u8,
        /// The valid bits.
        mask: u8,
    },
    /// A population's shape and map disagree in size.
    #[error("shape has {shape} neurons, map has {mapped}")]
    ShapeSize {
        /// Neurons of the shape.
        shape: u64,
        /// Neurons in the map.
        mapped: usize,
    },
    /// A population without neurons.
    #[error("a population needs at least one neuron")]
    EmptyPopulation,
    /// A neuron mapped by two populations.
    #[error("neuron {neuron} already holds {other}")]
    NeuronTaken {
        /// The neuron.
        neuron: u8,
        /// The population that holds it first.
        other: String,
    },
    /// A mapped neuron not marked used.
    #[error("neuron {0} is mapped but not marked used")]
    MappedUnused(u8),
    /// A route or tap on a neuron no population is placed on.
    #[error("neuron {0} holds no population")]
    NoPopulation(u8),
    /// More items in a list than [`limits`] allows.
    #[error("{found} items, at most {max}")]
    TooMany {
        /// Items in the list.
        found: usize,
        /// The most allowed.
        max: usize,
    },
    /// A second item with the name of an earlier one (`sensor`, `command` or `motor`).
    #[error("duplicate {0} name")]
    DuplicateName(&'static str),
    /// A select command with no values or too many.
    #[error("select {0}: a select command has 1..={max} values", max = limits::MAX_VALUES)]
    SelectValues(u32),
    /// A route onto a row that is not virtual.
    #[error("row {0} is not a virtual row (512..520)")]
    NotVirtualRow(u16),
    /// A route rate outside `(0, MAX_RATE_HZ]`.
    #[error("rate {0} Hz is outside (0, {max}] Hz", max = limits::MAX_RATE_HZ)]
    Rate(f64),
    /// A route from a sensor the image does not have.
    #[error("unknown sensor `{0}`")]
    UnknownSensor(String),
    /// A route from a bin the sensor does not have.
    #[error("bin {bin} of `{sensor}` (it has {bins} bins)")]
    NoSuchBin {
        /// The sensor.
        sensor: String,
        /// The bin.
        bin: u32,
        /// The sensor's bins.
        bins: u32,
    },
    /// A route from a command the image does not have.
    #[error("unknown command `{0}`")]
    UnknownCommand(String),
    /// A route from a value the select command does not have.
    #[error("value {value} of `{command}` (it has {values} values)")]
    NoSuchValue {
        /// The command.
        command: String,
        /// The value.
        value: u32,
        /// The command's values.
        values: u32,
    },
    /// A route from a value of a switch.
    #[error("`{0}` is a switch and takes no value")]
    SwitchValue(String),
    /// A sensor range end beyond [`limits::SENSOR_RANGE_LIMIT`].
    #[error("range {lo} .. {hi} is not within ±{limit:e}", limit = limits::SENSOR_RANGE_LIMIT)]
    RangeLimit {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A sensor range with `lo >= hi`.
    #[error("range {lo} .. {hi} is empty (needs lo < hi)")]
    EmptyRange {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A sensor with no bins or too many.
    #[error("{0} bins, a sensor has 1..={max}", max = limits::MAX_BINS)]
    Bins(u32),
    /// A tap window outside [`limits::WINDOW_RANGE_S`].
    #[error(
        "window {0} s is outside {min} ..= {max} s",
        min = limits::WINDOW_RANGE_S.0,
        max = limits::WINDOW_RANGE_S.1
    )]
    Window(f64),
    /// A tap's gain or offset beyond [`limits::MOTOR_LIMIT`].
    #[error("{what} {value} is not within ±{limit:e}", limit = limits::MOTOR_LIMIT)]
    MotorLimit {
        /// `gain` or `offset`.
        what: &'static str,
        /// Its value.
        value: f64,
    },
    /// A tap clamp with `lo > hi` or an end beyond [`limits::MOTOR_LIMIT`].
    #[error("clamp {lo} .. {hi} needs lo <= hi within ±{limit:e}", limit = limits::MOTOR_LIMIT)]
    Clamp {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// A tap that counts no neuron.
    #[error("counts no neuron")]
    NoNeurons,
    /// A tap that counts a neuron twice.
    #[error("neuron {0} is counted twice")]
    CountedTwice(u8),
    /// A programming word that does not encode.
    #[error("{0}")]
    Aer(AerWordError),
    /// The serialiser refused a section.
    #[error("postcard: {0}")]
    Postcard(postcard::Error),
    /// The encoded file is longer than its u32 length field can say.
    #[error("{0} bytes do not fit a u32 length")]
    TooLong(usize),
}

fn err(item: ImageItem, problem: ImageProblem) -> ImageError {
    ImageError { item, problem }
}

impl ChipImage {
    /// Check every invariant; the first violation is returned.
    pub fn validate(&self) -> Result<(), ImageError> {
        if self.meta.format_version != FORMAT_VERSION {
            return Err(err(
                ImageItem::FormatVersion,
                ImageProblem::FormatVersion(self.meta.format_version),
            ));
        }
        self.validate_biases()?;
        if self.neurons.len() != NEURONS {
            return Err(err(
                ImageItem::Neurons,
                ImageProblem::Count {
                    what: "neurons",
                    found: self.neurons.len(),
                    expected: NEURONS,
                },
            ));
        }
        validate_matrix(LatchArray::Stp, &self.stp, STP_MASK)?;
        validate_matrix(LatchArray::Ltp, &self.ltp, LTP_MASK)?;
        self.validate_map()?;
        self.validate_interface()?;
        self.validate_targets()
    }

    /// Every route and tap names a neuron a population is placed on.
    fn validate_targets(&self) -> Result<(), ImageError> {
        let unused = |n: u8| !self.neurons[usize::from(n)].used;
        for (i, r) in self.routes.iter().enumerate() {
            if unused(r.neuron) {
                return Err(err(
                    ImageItem::Route(i),
                    ImageProblem::NoPopulation(r.neuron),
                ));
            }
        }
        for (i, t) in self.taps.iter().enumerate() {
            if let Some(&n) = t.neurons.iter().find(|&&n| unused(n)) {
                return Err(err(tap_item(i, t), ImageProblem::NoPopulation(n)));
            }
        }
        Ok(())
    }

    fn validate_biases(&self) -> Result<(), ImageError> {
        if self.biases.len() != BIAS_COUNT {
            return Err(err(
                ImageItem::Biases,
                ImageProblem::Count {
                    what: "biases",
                    found: self.biases.len(),
                    expected: BIAS_COUNT,
                },
            ));
        }
        for (i, b) in self.biases.iter().enumerate() {
            let item = || ImageItem::Bias(i);
            if usize::from(b.id) != i {
                return Err(err(item(), ImageProblem::BiasOutOfOrder(b.id)));
            }
            if !b.current.is_finite() || b.current < 0.0 {
                return Err(err(item(), ImageProblem::NotPhysical(b.current)));
            }
            let ok = if bias::is_special(b.id) {
                b.code.coarse == 0 && b.code.fine < 64
            } else {
                b.code.coarse < bias::COARSE_COUNT
            };
            if !ok {
                return Err(err(
                    item(),
                    ImageProblem::BiasCode {
                        coarse: b.code.coarse,
                        fine: b.code.fine,
                        name: spec::bias_name(b.id),
                    },
                ));
            }
        }
        Ok(())
    }

    fn validate_map(&self) -> Result<(), ImageError> {
        let mut owner: Vec<Option<&str>> = vec![None; NEURONS];
        for (index, pop) in self.meta.populations.iter().enumerate() {
            let item = || ImageItem::Population {
                index,
                name: pop.name.clone(),
            };
            if pop.shape.len() != pop.phys.len() as u64 {
                return Err(err(
                    item(),
                    ImageProblem::ShapeSize {
                        shape: pop.shape.len(),
                        mapped: pop.phys.len(),
                    },
                ));
            }
            // Every population holds a neuron, so there are at most 256 of them.
            if pop.phys.is_empty() {
                return Err(err(item(), ImageProblem::EmptyPopulation));
            }
            for &n in &pop.phys {
                if let Some(other) = owner[usize::from(n)] {
                    return Err(err(
                        item(),
                        ImageProblem::NeuronTaken {
                            neuron: n,
                            other: other.to_string(),
                        },
                    ));
                }
                owner[usize::from(n)] = Some(&pop.name);
                if !self.neurons[usize::from(n)].used {
                    return Err(err(item(), ImageProblem::MappedUnused(n)));
                }
            }
        }
        Ok(())
    }

    /// The part of [`Self::validate`] that checks the host-side interface (sensors, commands,
    /// routes, taps): what a reader that builds encoders from an image relies on.
    pub fn validate_interface(&self) -> Result<(), ImageError> {
        use limits::*;
        for (item, found, max) in [
            (ImageItem::Sensors, self.sensors.len(), MAX_INTERFACES),
            (ImageItem::Commands, self.commands.len(), MAX_INTERFACES),
            (ImageItem::Taps, self.taps.len(), MAX_INTERFACES),
            (ImageItem::Routes, self.routes.len(), MAX_ROUTES),
        ] {
            if found > max {
                return Err(err(item, ImageProblem::TooMany { found, max }));
            }
        }
        for (index, s) in self.sensors.iter().enumerate() {
            let item = || ImageItem::Sensor {
                index,
                name: s.name.clone(),
            };
            if self.sensors[..index].iter().any(|o| o.name == s.name) {
                return Err(err(item(), ImageProblem::DuplicateName("sensor")));
            }
            validate_sensor(s).map_err(|p| err(item(), p))?;
        }
        for (index, c) in self.commands.iter().enumerate() {
            let item = || ImageItem::Command {
                index,
                name: c.name.clone(),
            };
            if self.commands[..index].iter().any(|o| o.name == c.name) {
                return Err(err(item(), ImageProblem::DuplicateName("command")));
            }
            if let CommandKind::Select(n) = c.kind
                && !(1..=MAX_VALUES).contains(&n)
            {
                return Err(err(item(), ImageProblem::SelectValues(n)));
            }
        }
        for (i, r) in self.routes.iter().enumerate() {
            self.validate_route(r)
                .map_err(|p| err(ImageItem::Route(i), p))?;
        }
        for (i, t) in self.taps.iter().enumerate() {
            // The robot has one command per motor: a second tap of it would never be heard.
            if self.taps[..i].iter().any(|o| o.motor == t.motor) {
                return Err(err(tap_item(i, t), ImageProblem::DuplicateName("motor")));
            }
            validate_tap(t).map_err(|p| err(tap_item(i, t), p))?;
        }
        Ok(())
    }

    fn validate_route(&self, r: &Route) -> Result<(), ImageProblem> {
        if !spec::VIRTUAL_ROWS.contains(&r.row) {
            return Err(ImageProblem::NotVirtualRow(r.row));
        }
        if !(r.rate_hz > 0.0 && r.rate_hz <= limits::MAX_RATE_HZ) {
            return Err(ImageProblem::Rate(r.rate_hz));
        }
        match &r.source {
            RouteSource::Tonic => Ok(()),
            RouteSource::Sensor { sensor, bin } => {
                let s = self
                    .sensors
                    .iter()
                    .find(|s| &s.name == sensor)
                    .ok_or_else(|| ImageProblem::UnknownSensor(sensor.clone()))?;
                if *bin >= s.bins {
                    return Err(ImageProblem::NoSuchBin {
                        sensor: sensor.clone(),
                        bin: *bin,
                        bins: s.bins,
                    });
                }
                Ok(())
            }
            RouteSource::Command { command, value } => {
                let c = self
                    .commands
                    .iter()
                    .find(|c| &c.name == command)
                    .ok_or_else(|| ImageProblem::UnknownCommand(command.clone()))?;
                match (c.kind, value) {
                    (_, None) => Ok(()),
                    (CommandKind::Select(n), Some(v)) if *v < n => Ok(()),
                    (CommandKind::Select(values), Some(value)) => Err(ImageProblem::NoSuchValue {
                        command: command.clone(),
                        value: *value,
                        values,
                    }),
                    (CommandKind::Switch, Some(_)) => {
                        Err(ImageProblem::SwitchValue(command.clone()))
                    }
                }
            }
        }
    }
}

fn tap_item(index: usize, t: &Tap) -> ImageItem {
    ImageItem::Tap {
        index,
        motor: t.motor.clone(),
    }
}

fn validate_sensor(s: &SensorSpec) -> Result<(), ImageProblem> {
    use limits::{MAX_BINS, SENSOR_RANGE_LIMIT};
    let within = |x: f64| x.abs() <= SENSOR_RANGE_LIMIT;
    let (lo, hi) = (s.lo, s.hi);
    if !(within(lo) && within(hi)) {
        return Err(ImageProblem::RangeLimit { lo, hi });
    }
    if lo >= hi {
        return Err(ImageProblem::EmptyRange { lo, hi });
    }
    if !(1..=MAX_BINS).contains(&s.bins) {
        return Err(ImageProblem::Bins(s.bins));
    }
    Ok(())
}

fn validate_tap(t: &Tap) -> Result<(), ImageProblem> {
    use limits::{MOTOR_LIMIT, WINDOW_RANGE_S};
    let (wmin, wmax) = WINDOW_RANGE_S;
    if !(wmin..=wmax).contains(&t.window_s) {
        return Err(ImageProblem::Window(t.window_s));
    }
    let within = |x: f64| x.abs() <= MOTOR_LIMIT;
    for (what, value) in [("gain", t.gain), ("offset", t.offset)] {
        if !within(value) {
            return Err(ImageProblem::MotorLimit { what, value });
        }
    }
    if let Some((lo, hi)) = t.clamp
        && !(within(lo) && within(hi) && lo <= hi)
    {
        return Err(ImageProblem::Clamp { lo, hi });
    }
    if t.neurons.is_empty() {
        return Err(ImageProblem::NoNeurons);
    }
    let mut seen = [false; NEURONS];
    for &n in &t.neurons {
        if std::mem::replace(&mut seen[usize::from(n)], true) {
            return Err(ImageProblem::CountedTwice(n));
        }
    }
    Ok(())
}

fn validate_matrix(array: LatchArray, m: &LatchMatrix, mask: u8) -> Result<(), ImageError> {
    match m.iter_set().find(|(_, _, b)| b & !mask != 0) {
        Some((post, pre, bits)) => Err(err(
            ImageItem::Latch { array, post, pre },
            ImageProblem::LatchBits { bits, mask },
        )),
        None => Ok(()),
    }
}
