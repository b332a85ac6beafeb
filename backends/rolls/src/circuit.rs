//! The circuit model behind the 67 biases: nominal constants of the ROLLS neuron, DPI synapse
//! and learning circuits, and the mapping between bias currents and physical model parameters
//! in both directions.
//!
//! Models and default values follow `docs/reference/rolls-chip.md` §3 (teili / Rockpool DPI forms,
//! Chicca et al. 2014; Brader, Senn & Fusi 2007 and Mitra, Fusi & Indiveri 2009 for the learning
//! block). Tags as in that document: **[S]** sourced, **[M]** calibrated with the numpy reference,
//! **[A]** an assumption of this model.
//!
//! # Reading of the biases
//!
//! Every bias is read as a current in A (`I = I_coarse · fine / 256`, see [`crate::bias`]).
//! A leak bias `I_τ` on a capacitance `C` gives `τ = C U_T / (κ I_τ)`; a pulse or refractory
//! bias charges a fixed charge `Q` so the duration is `Q / I` ([A], the charges below are chosen
//! so that the defaults of §3 come out). Bias currents below the transistor leakage `I_0` are
//! floored at `I_0` wherever they divide (a leak can never be smaller than the dark current) [A].
//!
//! | bias (id) | parameter |
//! |---|---|
//! | IF_TAU2_N (8), IF_TAU1_N (9) | soma leak `I_τ2` (reset default), `I_τ1` |
//! | IF_THR_N (12) | soma gain current `I_th` |
//! | IF_DC_P (7) | constant input `I_dc` |
//! | IF_RFR1_N (3) | refractory period `t_ref = Q_REF / I` [A]; IF_RFR2_N (4) not modelled [A] |
//! | IF_RST_N (0) | reset level `I_reset` |
//! | IF_AHW_P (5), IF_AHTAU_N (6), IF_ATHR_N (2) | adaptation jump weight `I_ca`, `I_τ,ahp`, `I_th,ahp` [A for ATHR] |
//! | IF_NMDA_N (10) | NMDA gate threshold `I_nmda` |
//! | `*_TAU_*`, `*_THR_*` of the 5 DPIs | `I_τ,s`, `I_th,s` per class |
//! | NPA_PWLK_P (44), PA_PWLK_P (57) | pulse width of the STP DPIs / the plastic DPI (`Q_PULSE / I`) |
//! | NPA_WEIGHT_EXC/EXC0/EXC1 (46/48/47), INH/INH0/INH1 (49/43/45) | STP weight branches (A) |
//! | VA_EXC_N (25), VA_INH_P (22) | virtual weights, row gains 1/8, 1/4, 1/2, 1 [A] |
//! | SL_CAW_N (21), SL_CATHR_P (18), SL_CATAU_P (20) | calcium DPI: weight, gain, leak [A] |
//! | SL_THMIN_N (16), SL_THDN_P (13), SL_THUP_P (19) | calcium thresholds θ1, θ2, θ3 (A) [A] |
//! | SL_MEMTHR_N (14) | membrane threshold θ_mem (A) |
//! | PA_DELTAUP_P (52), PA_DELTADN_N (53) | jumps `Δ = I · T_DELTA / Q_W` [A] |
//! | PA_WDRIFTUP_P (51), PA_WDRIFTDN_N (50) | drifts `α = I / Q_W` (1/s) [A] |
//! | PA_WTHR_P (55) | bistability threshold `θ_w = I / I_W_FULL` [A] |
//! | PA_WHIDN_N (54) | weight current of a high plastic synapse `I_w,high` |
//!
//! Not modelled (their value is kept in the bias set but has no effect): IF_BUF_P, IF_CASC_N,
//! IF_RFR2_N, SL_BUF_N, SL_WTA_P, the FB group, PDPI_BUF_N, PDPI_VMONPU_P, NPA_WEIGHT_STD_N
//! (short-term depression is off by default), PA_WDRIFT_P and the reference group 58-66.

use serde::{Deserialize, Serialize};

use crate::bias::{self, BIAS_COUNT, id};

/// Thermal voltage U_T in V [S teili/Rockpool].
pub const U_T: f64 = 0.025;
/// Mean subthreshold slope factor κ = (κ_n + κ_p)/2 = (0.75 + 0.66)/2 [S].
pub const KAPPA: f64 = (0.75 + 0.66) / 2.0;
/// Dark current I_0 in A [S]; the floor of every DPI current.
pub const I_0: f64 = 0.5e-12;
/// Membrane capacitance in F [A].
pub const C_MEM: f64 = 2.0e-12;
/// Capacitance of each DPI class (NPDPIE, NPDPII, PDPIE, VDPIE, VDPII) in F [A].
pub const C_SYN: [f64; 5] = [2.0e-12; 5];
/// Capacitance of the adaptation (AHP) integrator in F [A].
pub const C_AHP: f64 = 2.0e-12;
/// Capacitance of the calcium integrator in F [A].
pub const C_CA: f64 = 2.0e-12;
/// Spike threshold I_spkthr in A [S teili]; fixed by the circuit.
pub const I_SPKTHR: f64 = 1.0e-9;
/// Gain of the positive-feedback current I_again in A [S teili].
pub const I_AGAIN: f64 = 50e-12;
/// Threshold of the positive feedback I_ath in A [S teili].
pub const I_ATH: f64 = 0.5e-9;
/// Width of the positive-feedback sigmoid I_anorm in A [S teili].
pub const I_ANORM: f64 = 10e-12;
/// Charge that sets the refractory period: t_ref = Q_REF / I(IF_RFR1_N) [A].
pub const Q_REF: f64 = 2.0e-14;
/// Charge that sets a synaptic pulse width: t_pulse = Q_PULSE / I(*_PWLK_P) [A].
pub const Q_PULSE: f64 = 1.0e-14;
/// Pulse width of the virtual synapses, which have no pulse-width bias [A, M]: the calibration
/// cell of §4 uses 1 ms (only `I_w · t_pulse` matters).
pub const T_PULSE_VIRTUAL: f64 = 1.0e-3;
/// Pulse of the calcium integrator per post spike [A].
pub const T_PULSE_CA: f64 = 10e-6;
/// Duration of the weight-update pulse on a pre spike [A].
pub const T_DELTA: f64 = 10e-6;
/// Charge of a full swing (0 to w_max = 1) of the plastic weight capacitor [A].
pub const Q_W: f64 = 1.0e-11;
/// Current that corresponds to w = 1 at the bistability comparator [A].
pub const I_W_FULL: f64 = 1.0e-9;
/// \[A\] Gains of the four virtual rows of each group (rows 0..3 = 512..515 or 516..519), as
/// `rolls-chip.md` §3.4 proposes (MN `test_all.py` only says row 515 is the "stronger exc syn").
pub const VIRTUAL_ROW_GAIN: [f64; 4] = [0.125, 0.25, 0.5, 1.0];

/// Leak current that gives time constant `tau` on capacitance `c`: `τ = C U_T / (κ I_τ)`.
pub fn itau_for(c: f64, tau: f64) -> f64 {
    c * U_T / (KAPPA * tau)
}

/// Time constant of a leak `i_tau` on capacitance `c` (the leak is floored at `I_0`).
pub fn tau_for(c: f64, i_tau: f64) -> f64 {
    c * U_T / (KAPPA * i_tau.max(I_0))
}

/// The five DPI classes of a neuron, in monitor-address order (same order as
/// [`crate::aer::Dpi`]).
pub const DPI_CLASSES: [&str; 5] = ["NPDPIE", "NPDPII", "PDPIE", "VDPIE", "VDPII"];

/// Parameters of one DPI class (all neurons share them; mismatch comes on top).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DpiParams {
    /// Leak current I_τ,s in A.
    pub i_tau: f64,
    /// Gain current I_th,s in A (gain = I_th/I_τ).
    pub i_th: f64,
    /// Pulse-extender width in s.
    pub t_pulse: f64,
}

impl DpiParams {
    /// Charge a spike delivers through this DPI per ampere of weight current: gain × pulse
    /// width (the leak floored at `I_0`, as the emulator does). The time constant spreads the
    /// charge over time without changing it, so two DPIs with equal values drive a neuron to
    /// the same mean current at the same spike rate.
    pub fn charge_per_ampere(&self) -> f64 {
        self.i_th / self.i_tau.max(I_0) * self.t_pulse
    }
}

/// Soma parameters (one set for all neurons).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SomaParams {
    /// Leak current when the neuron is on τ1, in A.
    pub i_tau1: f64,
    /// Leak current when the neuron is on τ2 (the reset default), in A.
    pub i_tau2: f64,
    /// Gain current I_th in A.
    pub i_th: f64,
    /// Constant input current I_dc in A.
    pub i_dc: f64,
    /// Refractory period in s.
    pub t_ref: f64,
    /// Reset level I_reset in A.
    pub i_reset: f64,
    /// Adaptation jump weight I_ca in A (0 = adaptation off).
    pub i_ahp_w: f64,
    /// Adaptation leak I_τ,ahp in A.
    pub i_tau_ahp: f64,
    /// Adaptation gain I_th,ahp in A.
    pub i_th_ahp: f64,
    /// NMDA gate threshold on I_mem in A (0 = gate always open).
    pub i_nmda: f64,
}

/// Weight branches of the non-plastic (STP) array, in A.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StpLevels {
    /// Excitatory base branch (always on when connected).
    pub exc_base: f64,
    /// Excitatory W0 branch.
    pub exc_w0: f64,
    /// Excitatory W1 branch.
    pub exc_w1: f64,
    /// Inhibitory base branch.
    pub inh_base: f64,
    /// Inhibitory W0 branch.
    pub inh_w0: f64,
    /// Inhibitory W1 branch.
    pub inh_w1: f64,
}

impl StpLevels {
    /// Weight current of a synapse with the given latches (nominal, without mismatch).
    pub fn level(&self, exc: bool, w0: bool, w1: bool) -> f64 {
        let (b, a0, a1) = if exc {
            (self.exc_base, self.exc_w0, self.exc_w1)
        } else {
            (self.inh_base, self.inh_w0, self.inh_w1)
        };
        b + if w0 { a0 } else { 0.0 } + if w1 { a1 } else { 0.0 }
    }
}

/// Weights of the virtual synapses, in A; row `r` of a group gets `VIRTUAL_ROW_GAIN[r]` of it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VirtualWeights {
    /// VA_EXC_N: weight of the strongest excitatory row (515).
    pub exc: f64,
    /// VA_INH_P: weight of the strongest inhibitory row (519).
    pub inh: f64,
}

/// Parameters of the stop-learning block and the bistable plastic synapses.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearningParams {
    /// Calcium jump per post spike, in A (Ca is a current).
    pub ca_jump: f64,
    /// Calcium time constant in s.
    pub tau_ca: f64,
    /// Lower calcium bound θ1 (A).
    pub theta1: f64,
    /// Upper calcium bound for depression θ2 (A).
    pub theta2: f64,
    /// Upper calcium bound for potentiation θ3 (A).
    pub theta3: f64,
    /// Membrane threshold θ_mem (A).
    pub theta_mem: f64,
    /// Potentiation jump Δ+ (w units, w_max = 1).
    pub delta_up: f64,
    /// Depression jump Δ− (w units).
    pub delta_down: f64,
    /// Drift up α (1/s) when w > θ_w.
    pub alpha: f64,
    /// Drift down β (1/s) when w ≤ θ_w.
    pub beta: f64,
    /// Bistability threshold θ_w (w units).
    pub theta_w: f64,
    /// Weight current of a high synapse I_w,high (A); a low synapse gives 0 [A].
    pub i_w_high: f64,
}

/// All physical parameters of the chip model (chip-global; mismatch is applied per instance by
/// the emulator).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PhysicalParams {
    /// Soma.
    pub soma: SomaParams,
    /// The five DPI classes in the order NPDPIE, NPDPII, PDPIE, VDPIE, VDPII.
    pub dpi: [DpiParams; 5],
    /// STP weight branches.
    pub stp: StpLevels,
    /// Virtual synapse weights.
    pub virt: VirtualWeights,
    /// Learning block.
    pub learn: LearningParams,
}

/// A bias set that cannot be read as currents.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum CircuitError {
    /// A bias current is negative, NaN or infinite.
    #[error("bias {id} ({name}) = {value} A is not a finite non-negative current")]
    NotPhysical {
        /// Bias id.
        id: u8,
        /// Bias name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
}

/// DPI pulse-extender charge read: `t = Q_PULSE / I` (I floored at I_0).
fn pulse_from(i: f64) -> f64 {
    Q_PULSE / i.max(I_0)
}

/// The (tau bias, thr bias) ids of each DPI class.
const DPI_BIAS: [(u8, u8); 5] = [
    (id::NPDPIE_TAU_P, id::NPDPIE_THR_P),
    (id::NPDPII_TAU_P, id::NPDPII_THR_P),
    (id::PDPI_TAU_P, id::PDPI_THR_P),
    (id::VDPIE_TAU_P, id::VDPIE_THR_P),
    (id::VDPII_TAU_N, id::VDPII_THR_N),
];

impl PhysicalParams {
    /// The design values of §3 before bias quantisation (the calibration targets).
    ///
    /// Soma: τ2 = 20 ms, τ1 = 100 ms [A], gain I_th/I_τ2 = 4 [S Rockpool], t_ref = 2 ms [A],
    /// I_reset = I_0 [S Rockpool], adaptation off (τ_ahp = 50 ms), NMDA gate open, I_dc = 0.
    /// DPIs: τ = 10 ms (STP and virtual), 50 ms (plastic), gain 1 [M]; pulse 10 µs (STP,
    /// plastic) [S Rockpool], 1 ms (virtual) [M]. STP branches 50/100/200 nA so the four levels
    /// 50, 150, 250, 350 nA give jumps of ≈0.05-0.35 nA [A]. Virtual: VA_EXC calibrated so the
    /// profile protocol gives 94.7 Hz on average [M]; VA_INH the same. Learning: Brader
    /// constants with J_Ca = 1 pA, τ_Ca = 60 ms, θ = 3/4/13 pA, θ_mem = 0.15 nA, Δ = 0.1,
    /// α = β = 1/s, θ_w = 0.5 [A/S]; I_w,high = 13 nA so one high synapse at 100 Hz gives a mean
    /// 13 pA, ≈1/10 of the ≈0.13 nA drive at which the soma starts firing [A].
    pub fn nominal() -> Self {
        let i_tau2 = itau_for(C_MEM, 20e-3);
        let dpi = |k: usize, tau: f64, t_pulse: f64| {
            let i_tau = itau_for(C_SYN[k], tau);
            DpiParams {
                i_tau,
                i_th: i_tau,
                t_pulse,
            }
        };
        let i_tau_ahp = itau_for(C_AHP, 50e-3);
        PhysicalParams {
            soma: SomaParams {
                i_tau1: itau_for(C_MEM, 100e-3),
                i_tau2,
                i_th: 4.0 * i_tau2,
                i_dc: 0.0,
                t_ref: 2e-3,
                i_reset: I_0,
                i_ahp_w: 0.0,
                i_tau_ahp,
                i_th_ahp: i_tau_ahp,
                i_nmda: 0.0,
            },
            dpi: [
                dpi(0, 10e-3, 10e-6),
                dpi(1, 10e-3, 10e-6),
                dpi(2, 50e-3, 10e-6),
                dpi(3, 10e-3, T_PULSE_VIRTUAL),
                dpi(4, 10e-3, T_PULSE_VIRTUAL),
            ],
            stp: StpLevels {
                exc_base: 50e-9,
                exc_w0: 100e-9,
                exc_w1: 200e-9,
                inh_base: 50e-9,
                inh_w0: 100e-9,
                inh_w1: 200e-9,
            },
            virt: VirtualWeights {
                exc: VA_EXC_CALIBRATED,
                inh: VA_EXC_CALIBRATED,
            },
            learn: LearningParams {
                ca_jump: 1e-12,
                tau_ca: 60e-3,
                theta1: 3e-12,
                theta2: 4e-12,
                theta3: 13e-12,
                theta_mem: 0.15e-9,
                delta_up: 0.1,
                delta_down: 0.1,
                alpha: 1.0,
                beta: 1.0,
                theta_w: 0.5,
                i_w_high: 13e-9,
            },
        }
    }

    /// Read a bias set (currents in A by id) as physical parameters; see the module table.
    pub fn from_biases(b: &[f64; BIAS_COUNT]) -> Result<Self, CircuitError> {
        for (i, &v) in b.iter().enumerate() {
            if !v.is_finite() || v < 0.0 {
                return Err(CircuitError::NotPhysical {
                    id: bias::BIASES[i].id,
                    name: bias::BIASES[i].name,
                    value: v,
                });
            }
        }
        let g = |i: u8| b[usize::from(i)];
        let npa_pulse = pulse_from(g(id::NPA_PWLK_P));
        let pulses = [
            npa_pulse,
            npa_pulse,
            pulse_from(g(id::PA_PWLK_P)),
            T_PULSE_VIRTUAL,
            T_PULSE_VIRTUAL,
        ];
        let mut dpi = [DpiParams {
            i_tau: I_0,
            i_th: I_0,
            t_pulse: 0.0,
        }; 5];
        for (k, d) in dpi.iter_mut().enumerate() {
            let (tau_id, thr_id) = DPI_BIAS[k];
            *d = DpiParams {
                i_tau: g(tau_id),
                i_th: g(thr_id),
                t_pulse: pulses[k],
            };
        }
        let tau_ca = tau_for(C_CA, g(id::SL_CATAU_P));
        let ca_gain = g(id::SL_CATHR_P) / g(id::SL_CATAU_P).max(I_0);
        Ok(PhysicalParams {
            soma: SomaParams {
                i_tau1: g(id::IF_TAU1_N),
                i_tau2: g(id::IF_TAU2_N),
                i_th: g(id::IF_THR_N),
                i_dc: g(id::IF_DC_P),
                t_ref: Q_REF / g(id::IF_RFR1_N).max(I_0),
                i_reset: g(id::IF_RST_N),
                i_ahp_w: g(id::IF_AHW_P),
                i_tau_ahp: g(id::IF_AHTAU_N),
                i_th_ahp: g(id::IF_ATHR_N),
                i_nmda: g(id::IF_NMDA_N),
            },
            dpi,
            stp: StpLevels {
                exc_base: g(id::NPA_WEIGHT_EXC_P),
                exc_w0: g(id::NPA_WEIGHT_EXC0_P),
                exc_w1: g(id::NPA_WEIGHT_EXC1_P),
                inh_base: g(id::NPA_WEIGHT_INH_N),
                inh_w0: g(id::NPA_WEIGHT_INH0_N),
                inh_w1: g(id::NPA_WEIGHT_INH1_N),
            },
            virt: VirtualWeights {
                exc: g(id::VA_EXC_N),
                inh: g(id::VA_INH_P),
            },
            learn: LearningParams {
                ca_jump: ca_gain * g(id::SL_CAW_N) * (1.0 - (-T_PULSE_CA / tau_ca).exp()),
                tau_ca,
                theta1: g(id::SL_THMIN_N),
                theta2: g(id::SL_THDN_P),
                theta3: g(id::SL_THUP_P),
                theta_mem: g(id::SL_MEMTHR_N),
                delta_up: g(id::PA_DELTAUP_P) * T_DELTA / Q_W,
                delta_down: g(id::PA_DELTADN_N) * T_DELTA / Q_W,
                alpha: g(id::PA_WDRIFTUP_P) / Q_W,
                beta: g(id::PA_WDRIFTDN_N) / Q_W,
                theta_w: g(id::PA_WTHR_P) / I_W_FULL,
                i_w_high: g(id::PA_WHIDN_N),
            },
        })
    }

    /// The bias currents (A, by id) that [`PhysicalParams::from_biases`] reads back as `self`.
    ///
    /// Unmodelled biases get 0 (their lab defaults are "off" or voltages). The calcium gain bias
    /// SL_CATHR_P is set equal to SL_CATAU_P (gain 1) and the weight SL_CAW_N carries the jump.
    pub fn to_biases(&self) -> [f64; BIAS_COUNT] {
        let mut b = [0.0; BIAS_COUNT];
        let mut set = |i: u8, v: f64| b[usize::from(i)] = v;
        let s = &self.soma;
        set(id::IF_TAU1_N, s.i_tau1);
        set(id::IF_TAU2_N, s.i_tau2);
        set(id::IF_THR_N, s.i_th);
        set(id::IF_DC_P, s.i_dc);
        set(id::IF_RFR1_N, Q_REF / s.t_ref);
        set(id::IF_RST_N, s.i_reset);
        set(id::IF_AHW_P, s.i_ahp_w);
        set(id::IF_AHTAU_N, s.i_tau_ahp);
        set(id::IF_ATHR_N, s.i_th_ahp);
        set(id::IF_NMDA_N, s.i_nmda);
        for (k, d) in self.dpi.iter().enumerate() {
            let (tau_id, thr_id) = DPI_BIAS[k];
            set(tau_id, d.i_tau);
            set(thr_id, d.i_th);
        }
        set(id::NPA_PWLK_P, Q_PULSE / self.dpi[0].t_pulse);
        set(id::PA_PWLK_P, Q_PULSE / self.dpi[2].t_pulse);
        let p = &self.stp;
        set(id::NPA_WEIGHT_EXC_P, p.exc_base);
        set(id::NPA_WEIGHT_EXC0_P, p.exc_w0);
        set(id::NPA_WEIGHT_EXC1_P, p.exc_w1);
        set(id::NPA_WEIGHT_INH_N, p.inh_base);
        set(id::NPA_WEIGHT_INH0_N, p.inh_w0);
        set(id::NPA_WEIGHT_INH1_N, p.inh_w1);
        set(id::VA_EXC_N, self.virt.exc);
        set(id::VA_INH_P, self.virt.inh);
        let l = &self.learn;
        let i_catau = itau_for(C_CA, l.tau_ca);
        set(id::SL_CATAU_P, i_catau);
        set(id::SL_CATHR_P, i_catau);
        set(
            id::SL_CAW_N,
            l.ca_jump / (1.0 - (-T_PULSE_CA / l.tau_ca).exp()),
        );
        set(id::SL_THMIN_N, l.theta1);
        set(id::SL_THDN_P, l.theta2);
        set(id::SL_THUP_P, l.theta3);
        set(id::SL_MEMTHR_N, l.theta_mem);
        set(id::PA_DELTAUP_P, l.delta_up * Q_W / T_DELTA);
        set(id::PA_DELTADN_N, l.delta_down * Q_W / T_DELTA);
        set(id::PA_WDRIFTUP_P, l.alpha * Q_W);
        set(id::PA_WDRIFTDN_N, l.beta * Q_W);
        set(id::PA_WTHR_P, l.theta_w * I_W_FULL);
        set(id::PA_WHIDN_N, l.i_w_high);
        b
    }

    /// Soma time constant on τ2, in s.
    pub fn tau_mem2(&self) -> f64 {
        tau_for(C_MEM, self.soma.i_tau2)
    }
}

impl Default for PhysicalParams {
    /// The calibrated defaults: [`PhysicalParams::nominal`] passed through the coarse/fine bias
    /// code, so that a chip image holding [`quantise`]`(default().to_biases())` programs exactly
    /// these values (the residual against `nominal()` is at most 0.4 % per current, see
    /// `docs/emulator.md`).
    fn default() -> Self {
        let q = quantise(&Self::nominal().to_biases());
        // `quantise` only returns non-negative finite codes, so the read cannot fail; fall back
        // to the nominal values rather than panic if that invariant were ever broken.
        Self::from_biases(&q).unwrap_or_else(|_| Self::nominal())
    }
}

/// Calibrated virtual excitatory weight (VA_EXC_N) in A: the profile protocol (200 Hz regular
/// into row 515) gives a mean of 94.7 Hz over chip seeds 1-5 [M, `snn-runtime` profile tests].
pub const VA_EXC_CALIBRATED: f64 = 2.174e-9;

/// Each current replaced by the nearest current of its (coarse, fine) code
/// ([`crate::bias::best_code`]); negative or non-finite entries become 0.
pub fn quantise(b: &[f64; BIAS_COUNT]) -> [f64; BIAS_COUNT] {
    let mut q = [0.0; BIAS_COUNT];
    for (o, &v) in q.iter_mut().zip(b.iter()) {
        *o = bias::best_code(v)
            .ok()
            .and_then(|(c, f)| bias::code_current(c, f))
            .unwrap_or(0.0);
    }
    q
}

/// Hex blake3 digest of a bias set (the 67 currents as little-endian f64 bytes, in id order);
/// identifies the biases a mismatch profile was measured with.
pub fn bias_set_hash(b: &[f64; BIAS_COUNT]) -> String {
    let mut h = blake3::Hasher::new();
    for v in b {
        h.update(&v.to_le_bytes());
    }
    h.finalize().to_hex().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        if a == b { 0.0 } else { (a - b).abs() / b.abs() }
    }

    #[test]
    fn nominal_values_match_the_spec() {
        let p = PhysicalParams::nominal();
        assert!(rel(p.soma.i_tau2, 3.546e-12) < 1e-3, "{}", p.soma.i_tau2);
        assert!(rel(p.tau_mem2(), 20e-3) < 1e-12);
        assert!(rel(p.soma.i_th / p.soma.i_tau2, 4.0) < 1e-12);
        assert!(rel(tau_for(C_SYN[2], p.dpi[2].i_tau), 50e-3) < 1e-12);
        assert_eq!(p.stp.level(true, true, true), 350e-9);
    }

    #[test]
    fn biases_round_trip_exactly_before_quantisation() {
        let p = PhysicalParams::nominal();
        let b = p.to_biases();
        let back = PhysicalParams::from_biases(&b).expect("valid currents");
        let b2 = back.to_biases();
        for i in 0..BIAS_COUNT {
            assert!(rel(b2[i], b[i]) < 1e-9, "bias {i}: {} vs {}", b2[i], b[i]);
        }
        assert!(rel(back.learn.ca_jump, p.learn.ca_jump) < 1e-9);
        assert!(rel(back.soma.t_ref, p.soma.t_ref) < 1e-12);
        assert!(rel(back.learn.delta_up, p.learn.delta_up) < 1e-12);
    }

    #[test]
    fn defaults_survive_the_bias_code_and_stay_close_to_nominal() {
        let d = PhysicalParams::default();
        let b = d.to_biases();
        let q = quantise(&b);
        for i in 0..BIAS_COUNT {
            assert!(rel(q[i], b[i]) < 1e-9, "bias {i}: {} vs {}", q[i], b[i]);
        }
        // The residual is at most half a fine step: 1/(2·fine) of the code nearest the nominal.
        let n = PhysicalParams::nominal().to_biases();
        for i in 0..BIAS_COUNT {
            let (_, fine) = bias::best_code(n[i]).expect("non-negative");
            let bound = if n[i] == 0.0 {
                0.0
            } else {
                0.5 / f64::from(fine) + 1e-12
            };
            assert!(
                rel(b[i], n[i]) <= bound,
                "bias {i}: {} vs nominal {}",
                b[i],
                n[i]
            );
        }
    }

    #[test]
    fn bad_currents_are_errors_with_the_bias_name() {
        let mut b = PhysicalParams::nominal().to_biases();
        b[usize::from(id::IF_THR_N)] = -1.0;
        let e = PhysicalParams::from_biases(&b).expect_err("negative");
        assert!(e.to_string().contains("IF_THR_N"), "{e}");
        assert_ne!(bias_set_hash(&b), bias_set_hash(&quantise(&b)));
    }
}
