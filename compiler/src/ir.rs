//! The network IR: populations of neurons, synapses between them, external input routes and the
//! interface, stored in typed handle arenas with the source span beside every item; plus the
//! results of the later stages ([`Placement`], [`Quantized`]).
//!
//! # Invariants (hold for every `Network` produced by lowering; `validate` re-checks those
//! that a hand-built network could break and reports them as diagnostics, never panics)
//! 1. Neurons are numbered population by population: population `p` owns the contiguous
//!    neuron handles `p.first .. p.first + p.shape.len()`, populations in handle order, so the
//!    neuron arena is the concatenation of all populations. `neurons[n].pop` is the owner and
//!    `neurons[n].index` the logical (row-major for 2-D) index inside it.
//! 2. Every handle stored in an item (`pre`, `post`, `projection`, `target`, `sensor`, ...)
//!    indexes the arena of its own kind in the same network.
//! 3. A synapse on the plastic array has an `Excitatory` sign and a `plastic_init`; a synapse on
//!    the static array has `plastic_init == None`. Weights are non-zero (no synapse = no item).
//! 4. Spans are byte ranges into the one `.snn` source the network was lowered from; items
//!    created by the compiler for a construct (WTA pool, gate inverter) carry that construct's span.
//! 5. Handle order is creation order and is the order of every dump.
//!
//! Units: rates in Hz, times in seconds, real weights in multiples of the target's unit weight
//! (see `quant`). Chip-global parameters are passed through untouched in SI units.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};
use snn_lang::Span;

use crate::arena::{Arena, handle};

handle!(
    /// A population (`pop3`).
    PopId,
    "pop"
);
handle!(
    /// A logical neuron (`n17`).
    NeuronId,
    "n"
);
handle!(
    /// A synapse (`s42`).
    SynapseId,
    "s"
);
handle!(
    /// A projection: the synapses one language construct created together (`proj2`).
    ProjectionId,
    "proj"
);
handle!(
    /// An external input route onto one neuron (`in5`).
    InputId,
    "in"
);
handle!(
    /// A sensor (`sensor0`).
    SensorId,
    "sensor"
);
handle!(
    /// A command input (`cmd0`).
    CommandId,
    "cmd"
);
handle!(
    /// A motor output (`out0`).
    OutputId,
    "out"
);
handle!(
    /// A chip-global parameter (`param0`).
    ParamId,
    "param"
);
handle!(
    /// A learning gate of a plastic projection (`gate0`).
    GateId,
    "gate"
);

/// A lowered network, ready for validation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Network {
    /// Populations, in declaration order (compiler-made auxiliary ones after their construct).
    pub populations: Arena<PopId, Population>,
    /// All neurons, population by population (invariant 1).
    pub neurons: Arena<NeuronId, Neuron>,
    /// All on-chip synapses.
    pub synapses: Arena<SynapseId, Synapse>,
    /// The constructs that created the synapses.
    pub projections: Arena<ProjectionId, Projection>,
    /// External spike streams onto virtual synapses of single neurons.
    pub inputs: Arena<InputId, InputRoute>,
    /// Sensors whose value is binned into input routes.
    pub sensors: Arena<SensorId, Sensor>,
    /// Commands the experiment can issue, delivered through input routes.
    pub commands: Arena<CommandId, Command>,
    /// Motor outputs read as spike counts.
    pub outputs: Arena<OutputId, MotorOutput>,
    /// Chip-global parameters passed through to the back end.
    pub params: Arena<ParamId, ChipParam>,
    /// Learning gates of plastic projections.
    pub gates: Arena<GateId, PlasticGate>,
    /// Where each plastic projection's line writes its weight; a projection without an entry
    /// has the default weight. The back end refuses a program that sets the potentiated
    /// current both by a written weight and by a chip parameter.
    pub plastic_weights: BTreeMap<ProjectionId, Span>,
}

/// The shape of a population: its neurons are indexed row-major.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// `n` neurons in a row.
    D1(u32),
    /// `rows × cols` neurons; neuron `(r, c)` has logical index `r * cols + c`.
    D2(u32, u32),
}

impl Shape {
    /// Number of neurons.
    pub fn len(self) -> u32 {
        match self {
            Shape::D1(n) => n,
            Shape::D2(r, c) => r.saturating_mul(c),
        }
    }

    /// True for a shape without neurons.
    pub fn is_empty(self) -> bool {
        self.len() == 0
    }
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Shape::D1(n) => write!(f, "[{n}]"),
            Shape::D2(r, c) => write!(f, "[{r}x{c}]"),
        }
    }
}

/// Which leak time constant a neuron uses (targets with `per_neuron_tau_select`). Back ends
/// store it in their images as is (ROLLS: `Default` is `IF_TAU2_N`, `Alternative` `IF_TAU1_N`).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub enum TauSelect {
    /// The chip's default leak, every neuron's state after reset (ROLLS: τ2, `IF_TAU2_N`).
    #[default]
    Default,
    /// The alternative leak, selected per neuron (ROLLS: τ1, `IF_TAU1_N`, the word
    /// `1249026 + n`).
    Alternative,
}

/// Settings applied to every neuron of a population.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NeuronSettings {
    /// Leak time constant selection.
    pub tau: TauSelect,
}

/// Why a population exists.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PopRole {
    /// Declared by the user.
    Regular,
    /// Created by the compiler to implement a construct.
    Auxiliary(AuxKind),
}

/// Kinds of compiler-made populations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AuxKind {
    /// The inhibitory pool of a winner-take-all group.
    WtaPool,
    /// The tonic inverter of an "active" learning gate.
    GateInverter,
}

/// A user pin: the population occupies physical neurons `first .. first + count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pin {
    /// First physical neuron.
    pub first: u32,
    /// Number of physical neurons in the pinned range (must equal the population size).
    pub count: u32,
    /// Span of the pin clause (`at 0..5`).
    pub span: Span,
}

/// A population of neurons.
#[derive(Clone, Debug, PartialEq)]
pub struct Population {
    /// Name as written (auxiliary ones: `<construct>.pool`, `<construct>.inverter`).
    pub name: String,
    /// Shape (1-D or 2-D).
    pub shape: Shape,
    /// Span of the declaration.
    pub span: Span,
    /// First neuron handle (invariant 1); the population owns `first .. first + shape.len()`.
    pub first: NeuronId,
    /// Settings of every neuron of the population.
    pub settings: NeuronSettings,
    /// Optional user pin to physical neurons.
    pub pin: Option<Pin>,
    /// User-declared or compiler-made.
    pub role: PopRole,
}

impl Population {
    /// Number of neurons.
    pub fn len(&self) -> u32 {
        self.shape.len()
    }

    /// True if the population has no neuron.
    pub fn is_empty(&self) -> bool {
        self.shape.is_empty()
    }

    /// The neuron handles of this population, in logical order.
    pub fn neurons(&self) -> impl ExactSizeIterator<Item = NeuronId> + use<> {
        use crate::arena::Handle;
        let first = self.first.index();
        (first..first + self.len() as usize).map(NeuronId::from_index)
    }
}

/// One logical neuron.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Neuron {
    /// The owning population.
    pub pop: PopId,
    /// Logical (row-major) index inside the population.
    pub index: u32,
}

/// Which synapse array a synapse lives in.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum ArrayKind {
    /// The non-plastic array (`TargetSpec::static_array`).
    Static,
    /// The plastic array (`TargetSpec::plastic_array`).
    Plastic,
}

impl fmt::Display for ArrayKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ArrayKind::Static => "static",
            ArrayKind::Plastic => "plastic",
        })
    }
}

/// A synaptic weight as written in the source.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Weight {
    /// A chip level `±1..=±levels`: sign = excitatory/inhibitory; passes through quantisation.
    Level(i8),
    /// A real weight in multiples of the target's unit weight; negative = inhibitory.
    Real(f64),
}

impl Weight {
    /// True for an inhibitory weight.
    pub fn is_inhibitory(self) -> bool {
        match self {
            Weight::Level(l) => l < 0,
            Weight::Real(w) => w < 0.0,
        }
    }

    /// The sign of the weight.
    pub fn polarity(self) -> Polarity {
        if self.is_inhibitory() {
            Polarity::Inh
        } else {
            Polarity::Exc
        }
    }
}

impl fmt::Display for Weight {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Weight::Level(l) => write!(f, "L{l:+}"),
            Weight::Real(w) => write!(f, "{w:+.3}"),
        }
    }
}

/// Initial state of a bistable plastic synapse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlasticState {
    /// Depressed (low weight).
    Low,
    /// Potentiated (high weight).
    High,
}

/// One on-chip synapse from `pre` to `post`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Synapse {
    /// Pre-synaptic neuron.
    pub pre: NeuronId,
    /// Post-synaptic neuron.
    pub post: NeuronId,
    /// Array the synapse lives in.
    pub array: ArrayKind,
    /// Weight (for plastic synapses: the weight of the potentiated state).
    pub weight: Weight,
    /// Initial state; `Some` exactly for plastic synapses (invariant 3).
    pub plastic_init: Option<PlasticState>,
    /// The projection that created this synapse.
    pub projection: ProjectionId,
}

/// What a projection implements (for messages and dumps).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProjectionKind {
    /// A user projection with a pattern (one-to-one, all-to-all, pairs, index map).
    Pattern,
    /// Row excitation of a relation array.
    RelationRows,
    /// Column inhibition / release of a relation array.
    RelationColumns,
    /// Diagonal read-out of a relation array.
    RelationReadout,
    /// Members of a WTA group onto its inhibitory pool.
    WtaToPool,
    /// The WTA pool inhibiting the members.
    WtaInhibition,
    /// Direct lateral inhibition between WTA members (`lateral`).
    WtaLateral,
    /// Self-excitation of WTA members.
    WtaSelf,
    /// A plastic projection.
    Plastic,
    /// Gate wiring (gate neurons or inverter onto the pre population).
    Gate,
}

/// The synapses one construct created together.
#[derive(Clone, Debug, PartialEq)]
pub struct Projection {
    /// Human-readable description, e.g. `F -> delta (rows)`.
    pub name: String,
    /// Span of the construct.
    pub span: Span,
    /// What it implements.
    pub kind: ProjectionKind,
}

/// Sign of a synapse or input route.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Polarity {
    /// Excitatory.
    Exc,
    /// Inhibitory.
    Inh,
}

impl fmt::Display for Polarity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Polarity::Exc => "exc",
            Polarity::Inh => "inh",
        })
    }
}

/// Where an external spike stream comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum InputSource {
    /// Always on (tonic drive).
    Tonic,
    /// On while the sensor's value falls into bin `bin`.
    SensorBin {
        /// The sensor.
        sensor: SensorId,
        /// Bin index `0..bins`.
        bin: u32,
    },
    /// On while the command is active (with value `value` for a select command).
    Command {
        /// The command.
        command: CommandId,
        /// The selected value, or `None` for a switch / every value.
        value: Option<u32>,
    },
}

impl fmt::Display for InputSource {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            InputSource::Tonic => f.write_str("tonic"),
            InputSource::SensorBin { sensor, bin } => write!(f, "{sensor}.bin{bin}"),
            InputSource::Command {
                command,
                value: Some(v),
            } => write!(f, "{command}={v}"),
            InputSource::Command {
                command,
                value: None,
            } => write!(f, "{command}"),
        }
    }
}

/// An external spike stream onto a virtual synapse of one neuron.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InputRoute {
    /// When the stream is on.
    pub source: InputSource,
    /// The stimulated neuron.
    pub target: NeuronId,
    /// Which virtual synapse group (excitatory or inhibitory).
    pub polarity: Polarity,
    /// Spike rate while on, in Hz.
    pub rate_hz: f64,
    /// Virtual row requested by the source (`row k`), or `None` to let validation choose.
    pub row: Option<u8>,
    /// Span of the construct that created the route.
    pub span: Span,
}

/// A sensor binned into `bins` equal ranges of `lo..hi`.
#[derive(Clone, Debug, PartialEq)]
pub struct Sensor {
    /// Name as written.
    pub name: String,
    /// Channel read from the plant (e.g. `gyro`).
    pub channel: String,
    /// Lower bound of the first bin.
    pub lo: f64,
    /// Upper bound of the last bin.
    pub hi: f64,
    /// Number of bins.
    pub bins: u32,
    /// Span of the declaration.
    pub span: Span,
}

/// What a command carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommandKind {
    /// Selects one value `0..size`.
    Select {
        /// Number of values.
        size: u32,
    },
    /// On or off.
    Switch,
}

/// A command the experiment can issue.
#[derive(Clone, Debug, PartialEq)]
pub struct Command {
    /// Name as written.
    pub name: String,
    /// Select or switch.
    pub kind: CommandKind,
    /// Span of the declaration.
    pub span: Span,
}

/// A motor output: spike count of `neurons` per `window_s`, times `gain`, plus `offset`,
/// optionally clamped.
#[derive(Clone, Debug, PartialEq)]
pub struct MotorOutput {
    /// Name as written.
    pub name: String,
    /// The counted neurons.
    pub neurons: Vec<NeuronId>,
    /// Counting window in seconds.
    pub window_s: f64,
    /// Output per counted spike.
    pub gain: f64,
    /// Constant added to the output (0 unless written).
    pub offset: f64,
    /// Optional clamp `(lo, hi)` of the output value.
    pub clamp: Option<(f64, f64)>,
    /// Span of the declaration.
    pub span: Span,
}

/// A chip-global parameter passed through to the back end.
#[derive(Clone, Debug, PartialEq)]
pub struct ChipParam {
    /// Parameter name as the back end knows it.
    pub name: String,
    /// Value in SI units.
    pub value: f64,
    /// The SI unit (`Hz`, `s`, `A`, ...), empty if dimensionless.
    pub unit: String,
    /// Span of the setting.
    pub span: Span,
}

/// When a gate lets its plastic projection learn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GateMode {
    /// Learning only while a gate neuron fires.
    WhenActive,
    /// Learning only while every gate neuron is silent.
    WhenSilent,
}

/// The learning gate of a plastic projection.
#[derive(Clone, Debug, PartialEq)]
pub struct PlasticGate {
    /// The gated plastic projection.
    pub projection: ProjectionId,
    /// The neurons whose activity gates learning.
    pub gate_neurons: Vec<NeuronId>,
    /// Active or silent gating.
    pub mode: GateMode,
    /// The tonic inverter population (`WhenActive` gates only).
    pub inverter: Option<PopId>,
    /// Span of the gate clause.
    pub span: Span,
}

/// How a placement was computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum PlaceStrategy {
    /// Mismatch-aware: similar measured rates per population, flagged neurons excluded.
    #[default]
    Mismatch,
    /// First free neurons in order (baseline for comparison).
    Naive,
}

/// Measured-rate statistics of a set of physical neurons.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RateStats {
    /// Number of neurons.
    pub count: u32,
    /// Mean measured rate, Hz.
    pub mean: f64,
    /// Population standard deviation, Hz.
    pub std: f64,
    /// Largest minus smallest rate, Hz.
    pub range: f64,
}

/// The cost of one population in a placement.
#[derive(Clone, Debug, PartialEq)]
pub struct PopCost {
    /// The population.
    pub pop: PopId,
    /// Rates of its chosen neurons.
    pub stats: RateStats,
    /// Sum of squared deviations from the population mean, Hz² (its share of the objective).
    pub ssd: f64,
    /// Number of chosen neurons flagged hot or dead (non-zero only for naive placement).
    pub flagged: u32,
}

/// A placement: total, injective map from logical to physical neurons, with its cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Placement {
    /// `phys[n.index()]` is the physical neuron of logical neuron `n` (total and injective).
    pub phys: Vec<u32>,
    /// Strategy used.
    pub strategy: PlaceStrategy,
    /// Seed used (breaks ties between equal measured rates).
    pub seed: u64,
    /// Per population, in handle order.
    pub pops: Vec<PopCost>,
    /// Objective: sum over populations of `ssd`, Hz².
    pub objective: f64,
    /// Statistics of all usable (not flagged) neurons of the chip, for comparison.
    pub chip: RateStats,
}

impl Placement {
    /// The physical neuron of `n`.
    pub fn phys_of(&self, n: NeuronId) -> Option<u32> {
        use crate::arena::Handle;
        self.phys.get(n.index()).copied()
    }
}

/// The chosen level currents of one sign, in unit weights: level `k` (1-based) has current
/// `base + Σ branches[b]` over the bits `b` set in `k - 1` (ROLLS: I1 = base, I2 = base + w0,
/// I3 = base + w1, I4 = base + w0 + w1).
#[derive(Clone, Debug, PartialEq)]
pub struct LevelCurrents {
    /// The always-on base current.
    pub base: f64,
    /// The switchable branch currents (ROLLS: w0, w1).
    pub branches: Vec<f64>,
}

impl LevelCurrents {
    /// Current of every level, index `k - 1` for level `k`.
    pub fn levels(&self) -> Vec<f64> {
        let n = 1usize << self.branches.len();
        (0..n)
            .map(|k| {
                self.base
                    + self
                        .branches
                        .iter()
                        .enumerate()
                        .filter(|(b, _)| k & (1 << b) != 0)
                        .map(|(_, w)| w)
                        .sum::<f64>()
            })
            .collect()
    }
}

/// Quantisation report of one projection.
#[derive(Clone, Debug, PartialEq)]
pub struct QuantReport {
    /// The projection.
    pub projection: ProjectionId,
    /// Number of synapses.
    pub synapses: u32,
    /// Distinct levels used (signed, ascending).
    pub levels_used: Vec<i8>,
    /// Largest absolute error |realised − requested|, unit weights (0 for level weights).
    pub max_abs_error: f64,
    /// Largest relative error |realised − requested| / |requested|.
    pub max_rel_error: f64,
    /// Number of distinct requested real weights that share a level with another one.
    pub merged: u32,
}

/// Weight quantisation result.
#[derive(Clone, Debug, PartialEq)]
pub struct Quantized {
    /// Signed level of every static synapse (`levels[s.index()]`, `±1..=±levels`); 0 for a
    /// plastic synapse, whose potentiated weight is `quant::plastic_units`.
    pub levels: Vec<i8>,
    /// Excitatory level currents.
    pub exc: LevelCurrents,
    /// Inhibitory level currents (magnitudes).
    pub inh: LevelCurrents,
    /// One report per projection that has static synapses, in handle order.
    pub reports: Vec<QuantReport>,
}
