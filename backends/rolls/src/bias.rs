//! The 67 global biases of ROLLS: ids, names, groups and polarity.
//!
//! Source: `shared/docs/rolls-chip.md` §3.6 (MN `_utils/MN256R1Configurator.py`, SND `_biaslist.json`).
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
}
