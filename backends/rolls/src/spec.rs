//! The facts of the ROLLS chip (MN256R1) that the compiler, the image and the emulator share:
//! sizes, synapse rows, weight levels, the per-neuron τ select, default biases, and
//! [`Rolls`], the chip as a compilation [`Target`].
//!
//! Source: `docs/reference/rolls-chip.md` §1 (sizes and rows, MN `chipfiles/mn256r1.nhml`), §2.1 (the
//! address map [`addr`], used by [`crate::aer`]), §3.1 (neuron biases and their lab
//! defaults), §3.3 (the 4+4 levels of the non-plastic array and NCSRobotLib's level convention),
//! §3.4 (virtual rows), §3.6 (the 67 biases, all chip-global).

use std::ops::Range;

use serde::{Deserialize, Serialize};
use snn_compiler::{Target, TargetSpec};

use crate::bias::{self, BIAS_COUNT, BIASES};

/// The input address map of rolls-chip.md §2.1 (22-bit word addresses).
pub mod addr {
    /// Synapse rows per neuron (0..520).
    pub const ROWS: u32 = 520;
    /// Start of the stimulus space: `row * 256 + neuron`.
    pub const STIMULUS: u32 = 0;
    /// One past the stimulus space (520 * 256).
    pub const STIMULUS_END: u32 = ROWS * 256;
    /// Start of the STP (non-plastic array) latch writes: `+ (2*latch+value)*65536 + pre*256 + post`.
    pub const STP_LATCH: u32 = 133_632;
    /// One past the STP latch writes (5 latches × 2 values × 65536).
    pub const STP_LATCH_END: u32 = STP_LATCH + 10 * 65_536;
    /// Start of the LTP (plastic array) latch writes, same decode with 2 latches.
    pub const LTP_LATCH: u32 = 788_992;
    /// One past the LTP latch writes.
    pub const LTP_LATCH_END: u32 = LTP_LATCH + 4 * 65_536;
    /// Start of the LTP weight-state writes: `+ high*65536 + pre*256 + post`.
    pub const LTP_STATE: u32 = 1_051_136;
    /// One past the LTP weight-state writes.
    pub const LTP_STATE_END: u32 = LTP_STATE + 2 * 65_536;
    /// Route synapse (row, neuron) of the plastic/first 256 rows to the analog monitor.
    pub const MONITOR_SYNAPSE: u32 = 1_182_208;
    /// One past the synapse monitor routes.
    pub const MONITOR_SYNAPSE_END: u32 = MONITOR_SYNAPSE + 65_536;
    /// Route DPI `d` of neuron `n` to the monitor: `+ d*256 + n`.
    pub const MONITOR_DPI: u32 = 1_247_744;
    /// One past the DPI monitor routes (5 DPIs).
    pub const MONITOR_DPI_END: u32 = MONITOR_DPI + 5 * 256;
    /// Assert all reset lines (monitor latches).
    pub const RESET_ASSERT: u32 = 1_249_024;
    /// De-assert all reset lines.
    pub const RESET_DEASSERT: u32 = 1_249_025;
    /// Switch neuron `n` to leak bias τ1: `+ n`.
    pub const SET_TAU1: u32 = 1_249_026;
    /// Put every neuron back on τ2 (assert).
    pub const RESET_TAU2_ASSERT: u32 = 1_249_282;
    /// Put every neuron back on τ2 (de-assert; sent after τ1 writes by the lab software).
    pub const RESET_TAU2_DEASSERT: u32 = 1_249_283;
    /// Route the membrane of neuron `n` to the monitor: `+ n`.
    pub const MONITOR_MEMBRANE: u32 = 1_249_284;
    /// Analog monitor / ADC multiplexer select: `+ m`.
    pub const MUX: u32 = 1_249_542;
    /// One past the multiplexer selects. \[A\] No source gives the number of multiplexer settings;
    /// 256 (an 8-bit select) is assumed.
    pub const MUX_END: u32 = MUX + 256;
    /// Bit 31 marks a bias word on the USB/AEX board.
    pub const BIAS_FLAG: u32 = 1 << 31;
}

/// Number of neurons.
pub const NEURONS: usize = 256;
/// Synapse rows per neuron (plastic, non-plastic, virtual).
pub const ROWS: u16 = 520;
/// Rows of the plastic (LTP) array: row `pre` for pre neuron `pre`.
pub const PLASTIC_ROWS: Range<u16> = 0..256;
/// Rows of the non-plastic (STP) array: row `256 + pre`.
pub const NON_PLASTIC_ROWS: Range<u16> = 256..512;
/// Virtual excitatory rows (input only).
pub const VIRTUAL_EXC_ROWS: Range<u16> = 512..516;
/// Virtual inhibitory rows (input only).
pub const VIRTUAL_INH_ROWS: Range<u16> = 516..520;
/// All virtual rows.
pub const VIRTUAL_ROWS: Range<u16> = 512..520;
/// Cells of one 256 × 256 array.
pub const ARRAY_CELLS: usize = NEURONS * NEURONS;
/// Largest magnitude of a non-plastic weight level (levels are −4..=4, 0 = off).
pub const MAX_LEVEL: i8 = 4;

/// \[A\] Largest level current, in unit weights (level 1 at the default level currents 1, 2, 3, 4):
/// twice the default level 4. The bias generator itself reaches far higher (24 µA), but a
/// single synapse stronger than that saturates the DPI and no source calibrates the range.
pub const MAX_LEVEL_CURRENT: f64 = 8.0;

/// What a synapse row of a neuron is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub enum RowKind {
    /// Plastic array, driven by pre neuron `pre` (or an input event).
    Plastic {
        /// Pre-synaptic neuron.
        pre: u8,
    },
    /// Non-plastic array, driven by pre neuron `pre` (or an input event).
    NonPlastic {
        /// Pre-synaptic neuron.
        pre: u8,
    },
    /// Virtual excitatory row `k` (0..4) = row 512 + k.
    VirtualExc {
        /// Index in the group.
        k: u8,
    },
    /// Virtual inhibitory row `k` (0..4) = row 516 + k.
    VirtualInh {
        /// Index in the group.
        k: u8,
    },
}

/// The kind of synapse row `row`, `None` if `row >= 520`.
pub fn row_kind(row: u16) -> Option<RowKind> {
    // Each arm's subtraction leaves a value < 256, so the casts are exact.
    match row {
        0..256 => Some(RowKind::Plastic { pre: row as u8 }),
        256..512 => Some(RowKind::NonPlastic {
            pre: (row - 256) as u8,
        }),
        512..516 => Some(RowKind::VirtualExc {
            k: (row - 512) as u8,
        }),
        516..520 => Some(RowKind::VirtualInh {
            k: (row - 516) as u8,
        }),
        _ => None,
    }
}

/// The leak bias a neuron uses: the compiler's [`TauSelect`], stored in the image as is
/// (`Default` is `IF_TAU2_N`, every neuron's state after reset; `Alternative` is `IF_TAU1_N`,
/// selected per neuron by the word `1249026 + n`).
pub use snn_compiler::TauSelect;

/// The latch bits of a non-plastic synapse for an integer weight level, NCSRobotLib's convention
/// (NRL `ROLLSArchitecture.cpp::apply`): 0 = disconnected, sign = exc/inh,
/// |w| = 1, 2, 3, 4 ↦ (W0, W1) = (0,0), (1,0), (0,1), (1,1).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
pub struct StpLevel {
    /// Connect latch.
    pub connect: bool,
    /// Excitatory (true) or inhibitory.
    pub exc: bool,
    /// W0 branch.
    pub w0: bool,
    /// W1 branch.
    pub w1: bool,
}

impl StpLevel {
    /// The latches for `level` in −4..=4, `None` outside.
    pub fn from_level(level: i8) -> Option<StpLevel> {
        if level == 0 {
            return Some(StpLevel::default());
        }
        let m = level.unsigned_abs();
        if m > MAX_LEVEL.unsigned_abs() {
            return None;
        }
        Some(StpLevel {
            connect: true,
            exc: level > 0,
            w0: m == 2 || m == 4,
            w1: m >= 3,
        })
    }

    /// The level these latches give (0 if not connected).
    pub fn level(self) -> i8 {
        if !self.connect {
            return 0;
        }
        let m = 1 + i8::from(self.w0) + 2 * i8::from(self.w1);
        if self.exc { m } else { -m }
    }
}

/// Where a default bias value comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefaultSource {
    /// MN `_utils/biases/defaultBiases.txt` as quoted in rolls-chip.md (\[S\]).
    LabDefault,
    /// An engineering default of this crate (\[A\]); the doc comment of [`LAB_BIASES`] says why.
    Assumed,
}

/// The default code of one bias.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BiasDefault {
    /// Bias id.
    pub id: u8,
    /// Coarse index 0..8.
    pub coarse: u8,
    /// Fine value.
    pub fine: u8,
    /// HighBias (true) or LowBias.
    pub high: bool,
    /// Where the value comes from.
    pub source: DefaultSource,
}

/// Lab defaults quoted in rolls-chip.md: (id, coarse, fine, high).
const LAB_DEFAULTS: [(u8, u8, u8, bool); 19] = [
    (bias::id::IF_RST_N, 0, 0, true),
    (bias::id::IF_ATHR_N, 7, 0, true),
    (bias::id::IF_RFR1_N, 0, 255, true),
    (bias::id::IF_RFR2_N, 4, 128, true),
    (bias::id::IF_AHW_P, 7, 0, true),
    (bias::id::IF_AHTAU_N, 7, 0, true),
    (bias::id::IF_TAU2_N, 5, 20, false),
    (bias::id::IF_TAU1_N, 7, 40, false),
    (bias::id::IF_NMDA_N, 7, 0, true),
    (bias::id::IF_THR_N, 4, 255, true),
    (bias::id::FB_REF_P, 7, 0, true),
    (bias::id::FB_WTA_N, 7, 0, true),
    (bias::id::FB_BUF_P, 7, 0, true),
    (bias::id::FB_CASC_N, 7, 0, true),
    (bias::id::FB_INVERSE_TAIL_N, 7, 0, true),
    (bias::id::FB_INVERSE_REF_N, 7, 0, true),
    (bias::id::NPA_WEIGHT_STD_N, 7, 0, true),
    (bias::id::NPA_WEIGHT_EXC1_P, 2, 255, true),
    (bias::id::NPA_WEIGHT_EXC0_P, 2, 127, true),
];

/// The lab's bias set, in id order (`LAB_BIASES[i].id == i`): what MN's `defaultBiases.txt`
/// programs on a real chip, kept as a reference and an import path. Compiled images do not start
/// from it (see [`default_bias_currents`]): its currents belong to the real circuit, not to the
/// emulator's calibrated model.
///
/// \[S\] where rolls-chip.md quotes MN's `defaultBiases.txt` (the IF group except `IF_DC_P`,
/// `IF_BUF_P`, `IF_CASC_N`; the FB group; `NPA_WEIGHT_STD_N`, `NPA_WEIGHT_EXC0_P/EXC1_P`;
/// `PA_WDRIFT_P` = 105p, 99). Everything else is \[A\] "off" (15 pA, fine 0, HighBias), including
/// `IF_DC_P` (MN: 3.2u, 7): the DC current drives all 256 neurons alike, and compiled networks
/// make tonic activity with input routes (controller.md).
pub const LAB_BIASES: [BiasDefault; BIAS_COUNT] = lab_biases();

const fn lab_biases() -> [BiasDefault; BIAS_COUNT] {
    let mut out = [BiasDefault {
        id: 0,
        coarse: 7,
        fine: 0,
        high: true,
        source: DefaultSource::Assumed,
    }; BIAS_COUNT];
    let mut i = 0;
    while i < BIAS_COUNT {
        out[i].id = i as u8;
        if i == bias::id::SSP as usize || i == bias::id::SSN as usize {
            out[i].coarse = 0;
        }
        i += 1;
    }
    let mut k = 0;
    while k < LAB_DEFAULTS.len() {
        let (id, coarse, fine, high) = LAB_DEFAULTS[k];
        out[id as usize] = BiasDefault {
            id,
            coarse,
            fine,
            high,
            source: DefaultSource::LabDefault,
        };
        k += 1;
    }
    out[bias::id::PA_WDRIFT_P as usize] = BiasDefault {
        id: bias::id::PA_WDRIFT_P,
        coarse: 6,
        fine: 99,
        high: true,
        source: DefaultSource::LabDefault,
    };
    out
}

/// The bias currents (A, by id) a compiled image starts from: the emulator's calibrated design
/// values ([`crate::circuit::PhysicalParams::nominal`] read back as biases, rolls-chip.md §3).
/// Unmodelled biases are 0 ("off"). A program overrides biases through its `params` block.
pub fn default_bias_currents() -> [f64; BIAS_COUNT] {
    crate::circuit::PhysicalParams::nominal().to_biases()
}

/// The ROLLS chip as a compilation target.
#[derive(Clone, Debug, PartialEq)]
pub struct Rolls {
    spec: TargetSpec,
}

impl Rolls {
    /// The one ROLLS chip: 256 neurons in one core, two all-to-all 256 × 256 arrays (the plastic
    /// one excitatory only), 4 + 4 levels, 4 + 4 virtual rows, per-neuron τ select.
    pub fn new() -> Rolls {
        Rolls {
            // The generic single-core shape, with the numbers taken from the chip facts above
            // (one core: ROLLS has a single bias generator for all neurons).
            spec: TargetSpec {
                exc_levels: MAX_LEVEL.unsigned_abs(),
                inh_levels: MAX_LEVEL.unsigned_abs(),
                virtual_exc_rows: VIRTUAL_EXC_ROWS.len() as u8,
                virtual_inh_rows: VIRTUAL_INH_ROWS.len() as u8,
                max_level_current: MAX_LEVEL_CURRENT,
                ..TargetSpec::single_core("ROLLS", NEURONS as u32)
            },
        }
    }
}

impl Default for Rolls {
    fn default() -> Self {
        Rolls::new()
    }
}

impl Target for Rolls {
    fn spec(&self) -> &TargetSpec {
        &self.spec
    }

    fn rate_model(
        &self,
        net: &snn_compiler::Network,
        q: &snn_compiler::Quantized,
    ) -> Option<Box<dyn snn_compiler::RateModel>> {
        crate::rates::RollsRates::for_program(net, q)
            .map(|m| Box::new(m) as Box<dyn snn_compiler::RateModel>)
    }
}

/// The bias's name (`?` for an id above 66).
pub fn bias_name(id: u8) -> &'static str {
    BIASES.get(usize::from(id)).map_or("?", |b| b.name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_partition_the_520_rows() {
        assert_eq!(row_kind(0), Some(RowKind::Plastic { pre: 0 }));
        assert_eq!(row_kind(255), Some(RowKind::Plastic { pre: 255 }));
        assert_eq!(row_kind(256), Some(RowKind::NonPlastic { pre: 0 }));
        assert_eq!(row_kind(515), Some(RowKind::VirtualExc { k: 3 }));
        assert_eq!(row_kind(516), Some(RowKind::VirtualInh { k: 0 }));
        assert_eq!(row_kind(520), None);
        assert_eq!(u32::from(ROWS) * 256, addr::STIMULUS_END);
    }

    #[test]
    fn levels_follow_ncsrobotlib() {
        let l = |v| StpLevel::from_level(v).map(|s| (s.connect, s.exc, s.w0, s.w1));
        assert_eq!(l(0), Some((false, false, false, false)));
        assert_eq!(l(1), Some((true, true, false, false)));
        assert_eq!(l(2), Some((true, true, true, false)));
        assert_eq!(l(3), Some((true, true, false, true)));
        assert_eq!(l(-4), Some((true, false, true, true)));
        assert_eq!(l(5), None);
        assert_eq!(l(-5), None);
        for v in -4..=4 {
            assert_eq!(StpLevel::from_level(v).map(StpLevel::level), Some(v));
        }
    }

    #[test]
    fn lab_biases_cover_every_bias() {
        for (i, d) in LAB_BIASES.iter().enumerate() {
            assert_eq!(usize::from(d.id), i);
            assert!(d.coarse < 8);
        }
        let tau1 = LAB_BIASES[usize::from(bias::id::IF_TAU1_N)];
        assert_eq!((tau1.coarse, tau1.fine, tau1.high), (7, 40, false));
        let thr = LAB_BIASES[usize::from(bias::id::IF_THR_N)];
        assert_eq!(
            (thr.coarse, thr.fine, thr.source),
            (4, 255, DefaultSource::LabDefault)
        );
        let dc = LAB_BIASES[usize::from(bias::id::IF_DC_P)];
        assert_eq!((dc.fine, dc.source), (0, DefaultSource::Assumed));
    }

    #[test]
    fn default_currents_are_the_calibrated_design_values() {
        let b = default_bias_currents();
        // τ2 = 20 ms on C_mem = 2 pF: I = C U_T / (κ τ) = 3.546 pA (rolls-chip.md §3.1).
        let tau2 = b[usize::from(bias::id::IF_TAU2_N)];
        assert!((tau2 - 3.546e-12).abs() < 1e-15, "{tau2}");
        assert_eq!(b[usize::from(bias::id::IF_DC_P)], 0.0);
        assert!(b.iter().all(|v| v.is_finite() && *v >= 0.0));
    }

    #[test]
    fn rolls_target_spec() {
        let r = Rolls::new();
        let s = r.spec();
        assert_eq!(s.neurons, 256);
        assert_eq!(s.cores.len(), 1);
        assert_eq!(s.cores[0], 0..256);
        assert_eq!((s.exc_levels, s.inh_levels), (4, 4));
        assert_eq!((s.virtual_exc_rows, s.virtual_inh_rows), (4, 4));
        assert!(
            s.plastic_array
                .as_ref()
                .is_some_and(|a| a.excitatory_only && a.plastic)
        );
        assert!(s.per_neuron_tau_select);
    }
}
