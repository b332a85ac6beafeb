//! The 67 global biases of ROLLS: ids, names, groups and polarity.
//!
//! Source: `docs/reference/rolls-chip.md` §3.6 (MN `_utils/MN256R1Configurator.py`, SND `_biaslist.json`).
//! Every analog parameter of the chip is one of these biases and is shared by all 256 neurons.
//! The suffix of a name says whether the bias transistor is n-type (`_N`) or p-type (`_P`).

/// Number of bias ids (0..=66).
pub const BIAS_COUNT: usize = 67;

/// The functional group of a bias, as in the lab's bias list.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum BiasGroup {
    /// Neuron soma (ids 0-12).
    Neuron,
    /// Stop-learning / calcium block (13-21).
    StopLearning,
    /// Virtual synapses (22-27).
    Virtual,
    /// Undocumented feedback group (28-33), not modelled.
    Feedback,
    /// Plastic array (34-37, 50-57).
    Plastic,
    /// Non-plastic array (38-49).
    NonPlastic,
    /// Bias-generator references and spares (58-66).
    Reference,
}

/// Static facts of one bias.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BiasInfo {
    /// Bias id, the address in the bias word (bits 22..16).
    pub id: u8,
    /// Name as in the lab software, e.g. `IF_TAU1_N`.
    pub name: &'static str,
    /// Functional group.
    pub group: BiasGroup,
}

impl BiasInfo {
    /// True if the name ends in `_N` (n-type bias); p-type otherwise.
    pub fn is_ntype(&self) -> bool {
        self.name.ends_with("_N")
    }
}

macro_rules! biases {
    ($($id:literal $name:ident $group:ident),* $(,)?) => {
        /// All biases in id order; `BIASES[i].id == i`.
        pub const BIASES: [BiasInfo; BIAS_COUNT] = [
            $(BiasInfo { id: $id, name: stringify!($name), group: BiasGroup::$group }),*
        ];
        /// Bias ids by name.
        #[allow(missing_docs)]
        pub mod id {
            $(pub const $name: u8 = $id;)*
        }
    };
}

biases! {
    0 IF_RST_N Neuron, 1 IF_BUF_P Neuron, 2 IF_ATHR_N Neuron, 3 IF_RFR1_N Neuron, 4 IF_RFR2_N Neuron,
    5 IF_AHW_P Neuron, 6 IF_AHTAU_N Neuron, 7 IF_DC_P Neuron, 8 IF_TAU2_N Neuron, 9 IF_TAU1_N Neuron,
    10 IF_NMDA_N Neuron, 11 IF_CASC_N Neuron, 12 IF_THR_N Neuron,
    13 SL_THDN_P StopLearning, 14 SL_MEMTHR_N StopLearning, 15 SL_BUF_N StopLearning,
    16 SL_THMIN_N StopLearning, 17 SL_WTA_P StopLearning, 18 SL_CATHR_P StopLearning,
    19 SL_THUP_P StopLearning, 20 SL_CATAU_P StopLearning, 21 SL_CAW_N StopLearning,
    22 VA_INH_P Virtual, 23 VDPII_TAU_N Virtual, 24 VDPII_THR_N Virtual, 25 VA_EXC_N Virtual,
    26 VDPIE_TAU_P Virtual, 27 VDPIE_THR_P Virtual,
    28 FB_REF_P Feedback, 29 FB_WTA_N Feedback, 30 FB_BUF_P Feedback, 31 FB_CASC_N Feedback,
    32 FB_INVERSE_TAIL_N Feedback, 33 FB_INVERSE_REF_N Feedback,
    34 PDPI_BUF_N Plastic, 35 PDPI_VMONPU_P Plastic, 36 PDPI_TAU_P Plastic, 37 PDPI_THR_P Plastic,
    38 NPDPIE_THR_P NonPlastic, 39 NPDPIE_TAU_P NonPlastic, 40 NPDPII_TAU_P NonPlastic,
    41 NPDPII_THR_P NonPlastic, 42 NPA_WEIGHT_STD_N NonPlastic, 43 NPA_WEIGHT_INH0_N NonPlastic,
    44 NPA_PWLK_P NonPlastic, 45 NPA_WEIGHT_INH1_N NonPlastic, 46 NPA_WEIGHT_EXC_P NonPlastic,
    47 NPA_WEIGHT_EXC1_P NonPlastic, 48 NPA_WEIGHT_EXC0_P NonPlastic, 49 NPA_WEIGHT_INH_N NonPlastic,
    50 PA_WDRIFTDN_N Plastic, 51 PA_WDRIFTUP_P Plastic, 52 PA_DELTAUP_P Plastic,
    53 PA_DELTADN_N Plastic, 54 PA_WHIDN_N Plastic, 55 PA_WTHR_P Plastic, 56 PA_WDRIFT_P Plastic,
    57 PA_PWLK_P Plastic,
    58 BIAS_58 Reference, 59 BIAS_59 Reference, 60 BIAS_60 Reference, 61 BIAS_61 Reference,
    62 BIAS_62 Reference, 63 BIAS_63 Reference, 64 BUFFER_BIASES Reference, 65 SSP Reference,
    66 SSN Reference,
}

/// The bias with name `name`, if any.
pub fn by_name(name: &str) -> Option<&'static BiasInfo> {
    BIASES.iter().find(|b| b.name == name)
}

/// Coarse currents in A by coarse index 0..=7 (rolls-chip.md §2.3, MN `findCoarseAndFine`).
pub const COARSE_CURRENTS: [f64; 8] = [
    24e-6, 3.2e-6, 0.4e-6, 50e-9, 6.5e-9, 820e-12, 105e-12, 15e-12,
];

/// Number of coarse ranges.
pub const COARSE_COUNT: u8 = 8;

/// The bias-generator references SSP (65) and SSN (66) use a special word with a 6-bit fine value
/// and no coarse range.
pub fn is_special(id: u8) -> bool {
    id == id::SSP || id == id::SSN
}

/// The current in A that a (coarse, fine) code nominally produces: `I_coarse * fine / 256`.
/// `None` if `coarse >= 8`.
pub fn code_current(coarse: u8, fine: u8) -> Option<f64> {
    COARSE_CURRENTS
        .get(usize::from(coarse))
        .map(|c| c * f64::from(fine) / 256.0)
}

/// Why a physical current has no bias code.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum BiasCurrentError {
    /// The value is negative, NaN or infinite.
    #[error("bias current {0} A is not a finite non-negative number")]
    NotPhysical(f64),
}

/// The (coarse, fine) code whose nominal current is closest to `current` (in A) in relative terms.
///
/// Ties (several codes with the same relative error, e.g. 400 nA = coarse 1 fine 32 = coarse 2
/// fine 256) go to the largest fine value, which has the finest resolution around the target.
/// Zero maps to (7, 0), the "off" code of the lab's default bias files (`15p, 0`). Currents
/// above the largest code (24 µA · 255/256) get (0, 255); check [`relative_error`] if that matters.
pub fn best_code(current: f64) -> Result<(u8, u8), BiasCurrentError> {
    if !current.is_finite() || current < 0.0 {
        return Err(BiasCurrentError::NotPhysical(current));
    }
    if current == 0.0 {
        return Ok((7, 0));
    }
    let mut best = (7u8, 0u8);
    let mut best_err = f64::INFINITY;
    for (coarse, &ic) in (0u8..).zip(COARSE_CURRENTS.iter()) {
        // The two fine values around the ideal one are the only candidates in this range.
        let ideal = current * 256.0 / ic;
        let lo = ideal.floor().clamp(0.0, 255.0);
        for f in [lo, (lo + 1.0).min(255.0)] {
            // `f` is an integer in 0..=255 by the clamp above.
            let fine = f as u8;
            let err = relative_error(current, coarse, fine);
            let better =
                err < best_err - 1e-12 || ((err - best_err).abs() <= 1e-12 && fine > best.1);
            if better {
                best = (coarse, fine);
                best_err = err;
            }
        }
    }
    Ok(best)
}

/// `|I(coarse, fine) - current| / current` (infinite for an invalid coarse index; 0 if both are 0).
pub fn relative_error(current: f64, coarse: u8, fine: u8) -> f64 {
    match code_current(coarse, fine) {
        None => f64::INFINITY,
        Some(i) if current == 0.0 && i == 0.0 => 0.0,
        Some(_) if current == 0.0 => f64::INFINITY,
        Some(i) => (i - current).abs() / current,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_dense_and_in_order() {
        for (i, b) in BIASES.iter().enumerate() {
            assert_eq!(b.id as usize, i, "{}", b.name);
        }
        assert_eq!(by_name("IF_TAU1_N").map(|b| b.id), Some(id::IF_TAU1_N));
        assert_eq!(id::NPA_WEIGHT_INH_N, 49);
        assert!(BIASES[id::IF_THR_N as usize].is_ntype());
        assert!(!BIASES[id::IF_DC_P as usize].is_ntype());
    }
    #[test]
    fn code_currents_follow_the_coarse_table() {
        assert_eq!(code_current(0, 128), Some(12e-6));
        assert_eq!(code_current(7, 0), Some(0.0));
        assert_eq!(code_current(8, 1), None);
        let i = code_current(3, 64).unwrap_or_default();
        assert!((i - 12.5e-9).abs() < 1e-18);
    }

    #[test]
    fn best_code_picks_smallest_error_then_largest_fine() {
        // 12 µA is exact at coarse 0 fine 128; no other range reaches it.
        assert_eq!(best_code(12e-6), Ok((0, 128)));
        // 400 nA: coarse 1 fine 32 (3.2u*32/256) and coarse 2 fine 256 (not a code) -> coarse 1.
        // 200 nA: coarse 1 fine 16 and coarse 2 fine 128 are both exact: prefer fine 128.
        assert_eq!(best_code(200e-9), Ok((2, 128)));
        // 3.55 pA (the τ_mem leak): coarse 7 (15 pA) fine 60.59 -> 61 (3.574 pA, 0.7 %).
        assert_eq!(best_code(3.55e-12), Ok((7, 61)));
        assert_eq!(best_code(0.0), Ok((7, 0)));
        assert_eq!(best_code(1.0), Ok((0, 255)));
        assert!(best_code(-1e-9).is_err());
        assert!(best_code(f64::NAN).is_err());
        assert!(relative_error(3.55e-12, 7, 61) < 0.01);
    }
}
