//! [`ChipImage`]: everything needed to program one ROLLS chip and run it in a closed loop, as
//! plain data. It is written and read back by the binary (`binary`), text (`text`) and AER
//! (`program`) formats, and checked by [`ChipImage::validate`].
//!
//! Two parts:
//! - **hardware-visible**: the 67 bias codes, the τ select of each neuron, the latches of both
//!   256 × 256 arrays. These are what the AER word stream programs ([`ChipImage::hardware_only`]).
//! - **host-side**: requested physical bias values, which neurons are used, input routes, output
//!   taps, sensors, commands and metadata (versions, source hash, profile, seed, placement map).
//!   The interface software on the host needs them; they travel in the image, never in AER.
//!
//! Array cells are indexed `[post][pre]` like the chip (rolls-chip.md §1): cell `post * 256 + pre`
//! is synapse row `pre` (plastic) or `256 + pre` (non-plastic) of neuron `post`.

use serde::{Deserialize, Serialize};

use crate::aer::StpLatch;
use crate::bias::{self, BIAS_COUNT};
use crate::spec::{self, ARRAY_CELLS, NEURONS, StpLevel, TauSelect};

mod validate;

pub use validate::{ImageError, ImageItem, ImageProblem, LatchArray};

/// Version of the image schema (binary header, text header and [`Meta::format_version`]).
pub const FORMAT_VERSION: u16 = 2;

/// LTP cell bit: connect latch.
pub const LTP_CONNECT: u8 = 1;
/// LTP cell bit: broadcast latch.
pub const LTP_BROADCAST: u8 = 2;
/// LTP cell bit: weight state high (potentiated).
pub const LTP_HIGH: u8 = 4;
/// All valid LTP cell bits.
pub(crate) const LTP_MASK: u8 = 7;
/// All valid STP cell bits (bit `i` is latch [`StpLatch::ALL`]`[i]`).
pub(crate) const STP_MASK: u8 = 31;

/// A complete chip image.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChipImage {
    /// Versions, provenance and the logical → physical map.
    pub meta: Meta,
    /// All 67 biases in id order (`biases[i].id == i`).
    pub biases: Vec<BiasSetting>,
    /// All 256 neurons in physical order.
    pub neurons: Vec<NeuronSetting>,
    /// Non-plastic array latches, one byte per cell: bit `i` = [`StpLatch::ALL`]`[i]`.
    pub stp: LatchMatrix,
    /// Plastic array latches: [`LTP_CONNECT`], [`LTP_BROADCAST`], [`LTP_HIGH`] (initial state).
    pub ltp: LatchMatrix,
    /// Sensors the routes refer to.
    pub sensors: Vec<SensorSpec>,
    /// Commands the routes refer to.
    pub commands: Vec<CommandSpec>,
    /// External spike streams onto virtual rows.
    pub routes: Vec<Route>,
    /// Motor outputs read as spike counts.
    pub taps: Vec<Tap>,
}

/// Provenance of an image.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    /// Schema version ([`FORMAT_VERSION`]).
    pub format_version: u16,
    /// Version of the compiler that wrote the image.
    pub compiler_version: String,
    /// blake3 hash of the `.snn` source text.
    pub source_hash: [u8; 32],
    /// Chip id of the mismatch profile used for placement (empty if none).
    pub profile_chip_id: String,
    /// Seed of the placement.
    pub seed: u64,
    /// Placement strategy.
    pub placement: Strategy,
    /// The logical → physical map, one entry per population, in the compiler's handle order.
    pub populations: Vec<PopulationMap>,
}

/// How the placement was computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Strategy {
    /// Mismatch-aware placement.
    #[default]
    Mismatch,
    /// First free neurons (baseline).
    Naive,
}

impl Strategy {
    /// Name used in text and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Strategy::Mismatch => "mismatch",
            Strategy::Naive => "naive",
        }
    }
}

/// Shape of a population (logical indices are row-major for 2-D).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PopShape {
    /// `n` neurons.
    D1(u32),
    /// `rows × cols` neurons; `(r, c)` has logical index `r * cols + c`.
    D2(u32, u32),
}

impl PopShape {
    /// Number of neurons (saturating).
    pub fn len(self) -> u64 {
        match self {
            PopShape::D1(n) => u64::from(n),
            PopShape::D2(r, c) => u64::from(r) * u64::from(c),
        }
    }

    /// True if the shape has no neuron.
    pub fn is_empty(self) -> bool {
        self.len() == 0
    }

    /// The logical index `i` written as the compiler's messages do: `3` or `1,2`.
    pub fn index_label(self, i: u32) -> String {
        match self {
            PopShape::D1(_) => i.to_string(),
            PopShape::D2(_, c) if c > 0 => format!("{},{}", i / c, i % c),
            PopShape::D2(..) => i.to_string(),
        }
    }
}

/// Where the neurons of one population went.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PopulationMap {
    /// Population name (compiler-made ones contain a dot, e.g. `ms.pool`).
    pub name: String,
    /// Shape.
    pub shape: PopShape,
    /// `phys[i]` is the physical neuron of logical index `i`.
    pub phys: Vec<u8>,
    /// True for populations the compiler made (WTA pools, gate inverters).
    pub auxiliary: bool,
}

/// The coarse/fine code and flags of one bias, exactly what its bias word carries.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct BiasCode {
    /// Coarse index 0..8 (0 for SSP/SSN).
    pub coarse: u8,
    /// Fine value (0..64 for SSP/SSN).
    pub fine: u8,
    /// HighBias (true) or LowBias.
    pub high: bool,
    /// N-type (true) or p-type.
    pub ntype: bool,
    /// Cascode (true) or Normal.
    pub cascode: bool,
    /// Enabled.
    pub enable: bool,
}

/// Why a bias has its value.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum BiasOrigin {
    /// The back end's default ([`crate::spec::default_bias_currents`]).
    #[default]
    Default,
    /// Set from the program's `params` block.
    Param,
    /// Set by `emit` from the quantised weight levels (the non-plastic level currents).
    Weights,
}

impl BiasOrigin {
    /// The word the text form and `snn inspect` print (`default`, `param`, `weights`).
    pub fn name(self) -> &'static str {
        match self {
            BiasOrigin::Default => "default",
            BiasOrigin::Param => "param",
            BiasOrigin::Weights => "weights",
        }
    }
}

impl BiasCode {
    /// The four flags as the text form, `snn inspect` and the AER listing print them: `high`/`low`,
    /// `cascode`/`normal`, `n`/`p`, `on`/`off`.
    pub fn flag_words(self) -> [&'static str; 4] {
        [
            if self.high { "high" } else { "low" },
            if self.cascode { "cascode" } else { "normal" },
            if self.ntype { "n" } else { "p" },
            if self.enable { "on" } else { "off" },
        ]
    }
}

impl NeuronSetting {
    /// The words `used`/`unused` and `tau1`/`tau2` for a neuron the text forms list (one that is
    /// used or selects τ1, i.e. differs from a cleared chip), `None` for the others.
    pub fn listed_words(&self) -> Option<(&'static str, &'static str)> {
        let tau1 = self.tau == TauSelect::Alternative;
        (self.used || tau1).then_some((
            if self.used { "used" } else { "unused" },
            if tau1 { "tau1" } else { "tau2" },
        ))
    }
}

/// One bias: the requested physical value and its code.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BiasSetting {
    /// Bias id 0..=66.
    pub id: u8,
    /// Requested physical value in A (host-side; the chip gets [`BiasSetting::code`]). For
    /// SSP/SSN, which are references and not currents, it is 0.
    pub current: f64,
    /// The code sent to the chip.
    pub code: BiasCode,
    /// Default or set by the program.
    pub origin: BiasOrigin,
}

impl BiasSetting {
    /// The setting for a requested physical value: the closest code ([`bias::best_code`];
    /// special biases SSP/SSN get the 6-bit value 0), HighBias, Normal, enabled, polarity from
    /// the name. `None` for an id above 66 or a current that is negative or not finite.
    pub fn for_current(id: u8, current: f64, origin: BiasOrigin) -> Option<BiasSetting> {
        let info = bias::BIASES.get(usize::from(id))?;
        let (coarse, fine) = if bias::is_special(id) {
            (0, 0)
        } else {
            bias::best_code(current).ok()?
        };
        let current = if bias::is_special(id) { 0.0 } else { current };
        Some(BiasSetting {
            id,
            current,
            code: BiasCode {
                coarse,
                fine,
                high: true,
                ntype: info.is_ntype(),
                cascode: false,
                enable: true,
            },
            origin,
        })
    }

    /// The nominal current of the code, what the chip actually gets.
    pub fn code_current(&self) -> f64 {
        nominal_current(self.id, self.code)
    }
}

/// The nominal current of a code in A (0 for SSP/SSN and for invalid codes).
pub(crate) fn nominal_current(id: u8, code: BiasCode) -> f64 {
    if bias::is_special(id) {
        return 0.0;
    }
    bias::code_current(code.coarse, code.fine).unwrap_or(0.0)
}

/// Per-neuron settings.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NeuronSetting {
    /// Leak bias select (hardware-visible).
    pub tau: TauSelect,
    /// True if some population is placed on this neuron (host-side).
    pub used: bool,
}

/// A 256 × 256 matrix of latch bytes, cell `post * 256 + pre`.
#[derive(Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "Vec<u8>", into = "Vec<u8>")]
pub struct LatchMatrix {
    cells: Vec<u8>,
}

impl std::fmt::Debug for LatchMatrix {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "LatchMatrix({} set)", self.count_set())
    }
}

impl Default for LatchMatrix {
    fn default() -> Self {
        LatchMatrix {
            cells: vec![0; ARRAY_CELLS],
        }
    }
}

/// A latch matrix read with another number of cells than 65536.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("latch matrix has {0} cells, expected {ARRAY_CELLS}")]
pub struct MatrixSizeError(pub usize);

impl TryFrom<Vec<u8>> for LatchMatrix {
    type Error = MatrixSizeError;
    fn try_from(cells: Vec<u8>) -> Result<Self, MatrixSizeError> {
        if cells.len() == ARRAY_CELLS {
            Ok(LatchMatrix { cells })
        } else {
            Err(MatrixSizeError(cells.len()))
        }
    }
}

impl From<LatchMatrix> for Vec<u8> {
    fn from(m: LatchMatrix) -> Vec<u8> {
        m.cells
    }
}

impl LatchMatrix {
    /// The latch byte of synapse (pre → post).
    pub fn get(&self, post: u8, pre: u8) -> u8 {
        // The index is < 65536 = len by construction.
        self.cells[usize::from(post) * NEURONS + usize::from(pre)]
    }

    /// Set the latch byte of synapse (pre → post).
    pub fn set(&mut self, post: u8, pre: u8, bits: u8) {
        self.cells[usize::from(post) * NEURONS + usize::from(pre)] = bits;
    }

    /// All cells as a slice of 65536 bytes.
    pub fn cells(&self) -> &[u8] {
        &self.cells
    }

    /// Cells with any latch set, as `(post, pre, bits)`, in cell order (post, then pre).
    pub fn iter_set(&self) -> impl Iterator<Item = (u8, u8, u8)> + '_ {
        // i < 65536, so i / 256 and i % 256 fit in u8.
        self.cells
            .iter()
            .enumerate()
            .filter(|(_, b)| **b != 0)
            .map(|(i, &b)| ((i / NEURONS) as u8, (i % NEURONS) as u8, b))
    }

    /// Number of cells with any latch set.
    pub fn count_set(&self) -> usize {
        self.cells.iter().filter(|b| **b != 0).count()
    }
}

/// STP cell bits from a level's latches plus the broadcast latch.
pub fn stp_bits(level: StpLevel, broadcast: bool) -> u8 {
    let bit = |on: bool, l: StpLatch| u8::from(on) << l.index();
    bit(level.connect, StpLatch::Connect)
        | bit(level.exc, StpLatch::Exc)
        | bit(level.w0, StpLatch::W0)
        | bit(level.w1, StpLatch::W1)
        | bit(broadcast, StpLatch::Broadcast)
}

/// The latches of an STP cell byte (broadcast ignored).
pub(crate) fn stp_level(bits: u8) -> StpLevel {
    let on = |l: StpLatch| bits & (1 << l.index()) != 0;
    StpLevel {
        connect: on(StpLatch::Connect),
        exc: on(StpLatch::Exc),
        w0: on(StpLatch::W0),
        w1: on(StpLatch::W1),
    }
}

/// A sensor: `bins` equal bins over `lo..hi` of plant channel `channel`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SensorSpec {
    /// Name as written in the program.
    pub name: String,
    /// Plant channel, e.g. `gyro`.
    pub channel: String,
    /// Lower edge of bin 0.
    pub lo: f64,
    /// Upper edge of the last bin.
    pub hi: f64,
    /// Number of bins.
    pub bins: u32,
}

/// What a command carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CommandKind {
    /// Selects one value `0..size`.
    Select(u32),
    /// On or off.
    Switch,
}

/// A command the experiment can issue.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CommandSpec {
    /// Name as written.
    pub name: String,
    /// Select or switch.
    pub kind: CommandKind,
}

/// When a route's spike stream is on.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub enum RouteSource {
    /// Always.
    Tonic,
    /// While sensor `sensor` reads a value in bin `bin`.
    Sensor {
        /// Sensor name.
        sensor: String,
        /// Bin index.
        bin: u32,
    },
    /// While command `command` is on (switch, or any value if `value` is `None`) or has `value`.
    Command {
        /// Command name.
        command: String,
        /// The selected value.
        value: Option<u32>,
    },
}

/// An external spike stream into virtual row `row` of physical neuron `neuron`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Route {
    /// When it is on.
    pub source: RouteSource,
    /// Physical target neuron.
    pub neuron: u8,
    /// Virtual row 512..520 (512-515 excitatory, 516-519 inhibitory).
    pub row: u16,
    /// Rate while on, Hz (regular train).
    pub rate_hz: f64,
}

/// A motor output: spikes of `neurons` counted per `window_s`, times `gain`, plus `offset`,
/// clamped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tap {
    /// Motor output name.
    pub motor: String,
    /// Counted physical neurons.
    pub neurons: Vec<u8>,
    /// Counting window, s.
    pub window_s: f64,
    /// Output per counted spike.
    pub gain: f64,
    /// Constant added to the output (format 2; 0 = none).
    pub offset: f64,
    /// Optional clamp `(lo, hi)`.
    pub clamp: Option<(f64, f64)>,
}

/// The bounds a valid image stays within beyond the chip's own sizes, so that nothing a reader
/// builds from an image (bins, command values, trains, motor windows) is unbounded. They are
/// the `.snn` checker's bounds where it has them, so every compiled image is within them.
pub mod limits {
    /// Most bins of a sensor: the compiler gives bin `b` to neuron `b` of its target
    /// population, and the chip has 256 neurons.
    pub const MAX_BINS: u32 = crate::spec::NEURONS as u32;
    /// Most values of a select command (value `v` drives neuron `v` of its target).
    pub const MAX_VALUES: u32 = crate::spec::NEURONS as u32;
    /// Most sensors, commands or taps: the chip has 2048 virtual-row inputs (256 neurons × 8
    /// rows), and each sensor and command drives at least one of them.
    pub const MAX_INTERFACES: usize = crate::spec::NEURONS * 8;
    /// Most routes (32 per virtual-row input).
    pub const MAX_ROUTES: usize = 32 * MAX_INTERFACES;
    /// Highest route rate, Hz (the `.snn` bound, `snn_lang::MAX_RATE_HZ`).
    pub const MAX_RATE_HZ: f64 = snn_lang::MAX_RATE_HZ;
    /// Shortest and longest tap counting window, s (`snn_lang::WINDOW_RANGE_S`).
    pub const WINDOW_RANGE_S: (f64, f64) = snn_lang::WINDOW_RANGE_S;
    /// Largest magnitude of a sensor range end (`snn_lang::SENSOR_RANGE_LIMIT`).
    pub const SENSOR_RANGE_LIMIT: f64 = snn_lang::SENSOR_RANGE_LIMIT;
    /// Largest magnitude of a tap's gain, offset and clamp ends: a motor command is a 32-bit
    /// integer (`snn_lang::MOTOR_LIMIT`).
    pub const MOTOR_LIMIT: f64 = snn_lang::MOTOR_LIMIT;
}

impl Default for ChipImage {
    fn default() -> Self {
        ChipImage::new()
    }
}

impl ChipImage {
    /// An empty image: default biases ([`spec::default_bias_currents`], requested values kept
    /// in `current`), every neuron unused on τ2, no latch set, no routes.
    pub fn new() -> ChipImage {
        ChipImage {
            meta: Meta {
                format_version: FORMAT_VERSION,
                ..Meta::default()
            },
            biases: (0u8..)
                .zip(spec::default_bias_currents())
                .filter_map(|(id, i)| BiasSetting::for_current(id, i, BiasOrigin::Default))
                .collect(),
            neurons: vec![NeuronSetting::default(); NEURONS],
            stp: LatchMatrix::default(),
            ltp: LatchMatrix::default(),
            sensors: Vec::new(),
            commands: Vec::new(),
            routes: Vec::new(),
            taps: Vec::new(),
        }
    }

    /// The part a chip can hold: host-side fields reset (metadata, used flags, routes, taps,
    /// sensors, commands, bias origins), requested bias values replaced by the codes' nominal
    /// currents. `program::decode(program::encode(img)) == img.hardware_only()`.
    pub fn hardware_only(&self) -> ChipImage {
        let mut hw = ChipImage::new();
        for (dst, src) in hw.biases.iter_mut().zip(&self.biases) {
            dst.code = src.code;
            dst.current = src.code_current();
            dst.origin = BiasOrigin::Default;
        }
        for (dst, src) in hw.neurons.iter_mut().zip(&self.neurons) {
            dst.tau = src.tau;
        }
        hw.stp = self.stp.clone();
        hw.ltp = self.ltp.clone();
        hw
    }

    /// The non-plastic level of (pre → post): −4..=4, 0 = not connected.
    pub fn stp_level(&self, post: u8, pre: u8) -> i8 {
        stp_level(self.stp.get(post, pre)).level()
    }

    /// The plastic synapses (cells of the plastic array with any latch set) as
    /// `(post, pre, initially high)`, in cell order (post, then pre).
    pub fn plastic_synapses(&self) -> impl Iterator<Item = (u8, u8, bool)> + '_ {
        self.ltp
            .iter_set()
            .map(|(post, pre, bits)| (post, pre, bits & LTP_HIGH != 0))
    }

    /// What the chip gets: the nominal current of every bias code, in A, by id (the input of
    /// [`crate::circuit::PhysicalParams::from_biases`]); missing ids read as 0.
    pub fn code_currents(&self) -> [f64; BIAS_COUNT] {
        let mut out = [0.0; BIAS_COUNT];
        for b in &self.biases {
            if let Some(o) = out.get_mut(usize::from(b.id)) {
                *o = b.code_current();
            }
        }
        out
    }

    /// Number of used neurons.
    pub fn neurons_used(&self) -> usize {
        self.neurons.iter().filter(|n| n.used).count()
    }

    /// The bias with name `name`.
    pub fn bias(&self, name: &str) -> Option<&BiasSetting> {
        let info = bias::by_name(name)?;
        self.biases.get(usize::from(info.id))
    }

    /// For each physical neuron, the population index and logical index placed on it.
    pub fn reverse_map(&self) -> Vec<Option<(usize, u32)>> {
        let mut rev = vec![None; NEURONS];
        for (p, pop) in self.meta.populations.iter().enumerate() {
            for (i, &n) in (0u32..).zip(&pop.phys) {
                rev[usize::from(n)] = Some((p, i));
            }
        }
        rev
    }

    /// `name[index]` of the logical neuron on physical neuron `n`, if any.
    pub fn logical_name(&self, rev: &[Option<(usize, u32)>], n: u8) -> Option<String> {
        let (p, i) = (*rev.get(usize::from(n))?)?;
        let pop = self.meta.populations.get(p)?;
        Some(format!("{}[{}]", pop.name, pop.shape.index_label(i)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn new_image_is_valid_and_hardware_only_is_idempotent() {
        let img = ChipImage::new();
        assert_eq!(img.validate(), Ok(()));
        assert_eq!(img.biases.len(), 67);
        let hw = img.hardware_only();
        assert_eq!(hw.hardware_only(), hw);
        assert_eq!(hw.biases[9].current, hw.biases[9].code_current());
        // τ2 leak 3.546 pA -> coarse 7 (15 pA) fine 60.5 -> 61 (largest fine on near-tie).
        let tau2 = img.bias("IF_TAU2_N").map(|b| (b.code.coarse, b.code.fine));
        assert_eq!(tau2, Some((7, 61)));
        // The codes read back as the emulator's calibrated defaults.
        let p = crate::circuit::PhysicalParams::from_biases(&img.code_currents());
        assert_eq!(p, Ok(crate::circuit::PhysicalParams::default()));
    }

    #[test]
    fn stp_bits_round_trip_levels() {
        for level in -4..=4 {
            let l = StpLevel::from_level(level).unwrap_or_default();
            let bits = stp_bits(l, level == 3);
            assert_eq!(stp_level(bits).level(), level);
        }
        assert_eq!(
            stp_bits(StpLevel::from_level(2).unwrap_or_default(), false),
            0b0111
        );
        assert_eq!(
            stp_bits(StpLevel::from_level(-1).unwrap_or_default(), true),
            0b10001
        );
    }

    #[test]
    fn validate_reports_the_item_at_fault() {
        let mut img = ChipImage::new();
        img.routes.push(Route {
            source: RouteSource::Tonic,
            neuron: 3,
            row: 300,
            rate_hz: 10.0,
        });
        let e = img.validate().err().map(|e| e.to_string());
        assert_eq!(
            e.as_deref(),
            Some("routes[0]: row 300 is not a virtual row (512..520)")
        );
        img.routes[0].row = 512;
        img.routes[0].source = RouteSource::Sensor {
            sensor: "gyro".into(),
            bin: 0,
        };
        assert!(img.validate().is_err());
        img.routes.clear();
        img.ltp.set(1, 2, 8);
        assert_eq!(
            img.validate().err().map(|e| e.item.to_string()),
            Some("ltp[post 1][pre 2]".into())
        );
        img.ltp.set(1, 2, LTP_CONNECT | LTP_HIGH);
        img.meta.populations.push(PopulationMap {
            name: "a".into(),
            shape: PopShape::D1(1),
            phys: vec![5],
            auxiliary: false,
        });
        assert!(img.validate().is_err(), "mapped neuron not marked used");
        img.neurons[5].used = true;
        assert_eq!(img.validate(), Ok(()));
        assert_eq!(
            img.logical_name(&img.reverse_map(), 5).as_deref(),
            Some("a[0]")
        );
    }
}
