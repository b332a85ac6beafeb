//! The emulated ROLLS chip (`docs/reference/rolls-chip.md` §1-4; method and measured errors in
//! `docs/emulator.md`).
//!
//! A [`Chip`] is created from a seed (its frozen mismatch) and programmed only by AER words
//! ([`Chip::apply`], the typed [`AerWord`] of `snn-rolls`), which dispatch to a low-level API
//! (`write_stp_latch`, `write_ltp_latch`, `write_ltp_state`, `set_tau1`, `reset_tau2`,
//! `set_bias`). Stimuli are (address < 133120, time in µs) events queued with
//! [`Chip::push_stimulus`]; [`Chip::run_until`] advances the chip and appends output events
//! `(t_us, neuron)`. A closed loop alternates pushing the next few ms of stimuli and running.
//!
//! Time is a grid of 10 µs ticks: stimuli are delivered at the first tick at or after their
//! time. Neurons are integrated independently between events; recurrent spikes (through the
//! connect latches of both arrays) are exchanged at window boundaries (one tick for the
//! reference integrator, [`ChipConfig::window_ticks`] for the fast one) and reach each post at
//! their exact spike time in its synapses. Neurons the programming leaves idle sleep and cost
//! nothing.

pub mod mismatch;
pub mod neuron;
mod pending;
pub mod plastic;
pub mod testnet;

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use snn_rolls::bias::{self, BIAS_COUNT};
use snn_rolls::circuit::{CircuitError, I_0, PhysicalParams};
use snn_rolls::{AerWord, AerWordError, LtpLatch, StpLatch};

use crate::interface::StimulusTrains;
use mismatch::ChipMismatch;
pub use mismatch::MismatchSpec;
pub use neuron::{DT, FastTol};
use neuron::{LEVELS, NeuronConsts, NeuronState, deliver, inhibitory, stp_weight};
use pending::Pending;
use plastic::{PlasticArray, SynParams};

/// Number of neurons.
pub const NEURONS: usize = 256;
/// One past the largest stimulus address (520 rows × 256 neurons).
pub const STIMULUS_END: u32 = 520 * 256;
/// Sub-threshold common input used by [`Chip::read_plastic_by_spikes`] (A): alone it brings
/// I_mem to ≈0.3 nA, below the positive-feedback threshold; one high plastic synapse driven at
/// 1 kHz adds ≈0.13 nA of input and makes the neuron fire.
pub const READOUT_DC: f64 = 80e-12;
/// Ticks per µs denominator: one tick is 10 µs.
const TICK_US: u64 = 10;
/// [`Chip::push_trains`] merges the runs of at most this many (train, target) pairs into one
/// neuron (the merge costs O(pairs) per run); beyond it sorts that neuron's inputs.
const MERGE_MAX: usize = 8;

/// Which integrator the chip uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Integrator {
    /// Forward Euler at the 10 µs tick (the numpy reference).
    Reference,
    /// The reference with `k` forward-Euler substeps of `DT/k` per tick (events, pulse ends,
    /// refractory counts and spike times stay on the tick grid;
    /// `NeuronState::step_reference_sub`): a convergence study of the reference's own
    /// first-order error. `ReferenceSub(1)` is `Reference`, bit for bit.
    ReferenceSub(u32),
    /// Exact synapses; soma exact where separable, Dormand–Prince 5(4) around I_ath.
    Fast(FastTol),
}

/// Configuration of an emulated chip instance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChipConfig {
    /// Mismatch strengths.
    pub mismatch: MismatchSpec,
    /// Integrator.
    pub integrator: Integrator,
    /// Fast integrator: recurrent spikes are exchanged every this many ticks, and a neuron with
    /// recurrent inputs never steps further than this (so a recurrent spike reaches its post's
    /// soma at most this late; its synapse gets it exactly).
    pub window_ticks: u64,
}

impl Default for ChipConfig {
    fn default() -> Self {
        ChipConfig {
            mismatch: MismatchSpec::default(),
            integrator: Integrator::Fast(FastTol::default()),
            window_ticks: 128,
        }
    }
}

impl ChipConfig {
    /// The default configuration with the reference integrator.
    pub fn reference() -> Self {
        ChipConfig {
            integrator: Integrator::Reference,
            ..Self::default()
        }
    }

    /// The default configuration with the reference integrator at `k` substeps per tick
    /// ([`Integrator::ReferenceSub`]).
    pub fn reference_sub(k: u32) -> Self {
        ChipConfig {
            integrator: Integrator::ReferenceSub(k),
            ..Self::default()
        }
    }
}

/// One input event: a spike into synapse row `addr / 256` of neuron `addr % 256`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Stimulus {
    /// Time in µs.
    pub t_us: u64,
    /// Stimulus address, `row * 256 + neuron`, below 133120.
    pub addr: u32,
}

/// One output event.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct OutEvent {
    /// Spike time in µs (the end of the 10 µs tick in which the neuron crossed threshold).
    pub t_us: u64,
    /// Neuron 0..255.
    pub neuron: u8,
}

/// Errors of the emulator API (all are caller input errors).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EmuError {
    /// A stimulus address outside `[0, 133120)`.
    #[error("stimulus address {0} is outside [0, 133120)")]
    BadAddress(u32),
    /// A stimulus earlier than the chip's clock.
    #[error("stimulus at {t_us} µs is before the chip's time {now_us} µs")]
    InThePast {
        /// Stimulus time.
        t_us: u64,
        /// Chip time.
        now_us: u64,
    },
    /// A bias id above 66.
    #[error("bias id {0} is not in 0..=66")]
    BadBiasId(u8),
    /// A bias current that cannot be read.
    #[error(transparent)]
    Circuit(#[from] CircuitError),
    /// A raw word that does not decode.
    #[error("AER word {word:#x}: {error}")]
    Decode {
        /// The raw word.
        word: u32,
        /// Why it does not decode.
        error: AerWordError,
    },
}

/// One entry per neuron: a fixed-length array, so an index that comes from a `u8` needs no
/// bounds check.
type PerNeuron<T> = Box<[T; NEURONS]>;

/// A [`PerNeuron`] with entry `n` = `f(n)`.
fn per_neuron<T>(f: impl FnMut(usize) -> T) -> PerNeuron<T> {
    let v: Box<[T]> = (0..NEURONS).map(f).collect();
    match v.try_into() {
        Ok(a) => a,
        Err(_) => unreachable!("NEURONS entries"),
    }
}

/// [`Chip::push_events`]'s shortcut for one neuron: the µs time and address of the next
/// input of its back train (the one [`Pending::push`] would take in its common case), and
/// how many more inputs the train takes (`room` when armed, `left` still).
#[derive(Clone, Copy, Debug)]
struct PushFast {
    next_us: u64,
    period_us: u64,
    key: u32,
    room: u16,
    left: u16,
}

impl PushFast {
    /// Disarmed for neuron `n`: the key is an address of another neuron (`n ^ 1`), which no
    /// input of `n` has.
    fn disarmed(n: usize) -> Self {
        PushFast {
            next_us: u64::MAX,
            period_us: 0,
            key: (n as u32) ^ 1,
            room: 0,
            left: 0,
        }
    }
}

/// STP latch bits in [`Chip`]'s matrix (same indices as [`StpLatch::index`]).
mod stp_bit {
    pub const CONNECT: u8 = 1;
    pub const EXC: u8 = 2;
    pub const W0: u8 = 4;
    pub const W1: u8 = 8;
}

/// The bits of [`Chip`]'s per-neuron input flags (rebuilt with the fan-out).
mod in_flag {
    /// Any recurrent input (its soma steps are capped at the window).
    pub const FAN: u8 = 1;
    /// An excitatory (or plastic) recurrent input: only these need the window cap while
    /// the soma is pinned at the floor (a late inhibitory spike changes nothing there but
    /// the DPI, which gets it exactly).
    pub const EXC: u8 = 2;
    /// A recurrent plastic input (the fast integrator records the membrane).
    pub const LTP: u8 = 4;
}

/// What one [`Chip::run_until`] reads once for all its windows and neurons (the run loop
/// writes the neuron state through pointers the compiler cannot prove apart from the chip's
/// configuration, so `advance` read the integrator again in every call: ≈ 10 instructions,
/// nearly one call per soma step, as the window caps a recurrent neuron's step). With the
/// one-byte input flags: −0.28 M instructions per simulated s in the learning replay,
/// −0.30 M in the sweep's; `record` as one flag test another −0.11 M in each.
#[derive(Clone, Copy, Debug)]
struct RunParams {
    /// The run's end (tick).
    end: u64,
    /// The cap on a recurrent post's step (ticks: a power of two not above the window).
    cap: u64,
    /// The fast integrator's tolerances; `None`: the reference.
    fast: Option<FastTol>,
    /// The reference's substeps per tick.
    substeps: u32,
    /// The input flags whose neurons record their membrane ([`in_flag::LTP`] with the fast
    /// integrator, none with the reference).
    record: u8,
}

/// Where a neuron is in the run loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Awake {
    /// Stationary until its next input (it has a wake-up entry at or before it).
    Asleep,
    /// In [`Chip::active`]: visited every window.
    Active,
    /// In [`Chip::parked`]: idle until the end of the current `run_until`.
    Parked,
}

/// The emulated chip.
#[derive(Clone, Debug)]
pub struct Chip {
    seed: u64,
    cfg: ChipConfig,
    biases: [f64; BIAS_COUNT],
    params: PhysicalParams,
    mm: ChipMismatch,
    consts: PerNeuron<NeuronConsts>,
    state: PerNeuron<NeuronState>,
    /// STP latches, `post * 256 + pre`, bits as [`StpLatch::index`].
    stp: Vec<u8>,
    /// LTP latches, `post * 256 + pre`, bit 0 connect, bit 1 broadcast.
    ltp: Vec<u8>,
    plastic: PlasticArray,
    fan_stp: PerNeuron<Vec<u8>>,
    fan_ltp: PerNeuron<Vec<u8>>,
    /// Per neuron, which recurrent inputs it has ([`in_flag`]): one byte, so the run loop
    /// reads them in one load per call.
    inputs: PerNeuron<u8>,
    /// Per post neuron, for the robust floor step ([`NeuronState::step_robust`]): per DPI
    /// class the most current one spike of each excitatory (or plastic, taken as high) pre
    /// can add, summed over those pres (`g I_w (1 − e^{−w DT/τ})`: the pulse's rise, which
    /// then only decays), and the shortest spike interval of those pres (`n_ref + 1`
    /// ticks). Rebuilt with the fan-out.
    exc_bound: PerNeuron<([f64; 5], u64)>,
    fan_dirty: bool,
    /// Per neuron, the inputs that lie ahead of it (regular runs as one train entry).
    pending: PerNeuron<Pending>,
    /// Per neuron, asleep, in `active` or in `parked`.
    awake: PerNeuron<Awake>,
    /// [`Chip::push_events`]'s shortcut for the next input of a neuron's back train (all
    /// disarmed outside that call), and the neurons it armed.
    push_fast: PerNeuron<PushFast>,
    push_armed: Vec<u8>,
    /// [`Chip::push_trains`]' scratch: per neuron the number of (train, target) pairs that
    /// reach it (0 outside that call); the pairs (neuron, train index, address) into
    /// neurons reached more than once; the expanded events of a slice with a rejected input
    /// and the expansion's (time, train) pairs (also a many-pair neuron's (time, pair)).
    train_hits: PerNeuron<u32>,
    train_multi: Vec<(u8, u32, u32)>,
    train_rest: Vec<(u64, u32)>,
    train_spikes: Vec<(u64, usize)>,
    /// The awake neurons, in no particular order (each neuron's window is independent of
    /// the others': see `run_until`).
    active: Vec<u8>,
    /// Within `run_until`: awake neurons that are idle until the end of the run, out of
    /// `active` (an entry whose neuron is no longer [`Awake::Parked`] is stale). Empty
    /// outside it.
    parked: Vec<u8>,
    /// Test only: park no neuron (the plain loop), and how many were parked.
    #[cfg(test)]
    no_park: bool,
    #[cfg(test)]
    parks: u64,
    wake: BinaryHeap<Reverse<(u64, u8)>>,
    spikes: Vec<(u64, u8)>,
    /// [`Self::run_to`]'s reused buffer of output events (no allocation per loop slice).
    out_events: Vec<OutEvent>,
    now: u64,
}

impl Chip {
    /// A fresh chip instance `seed` with the default biases ([`PhysicalParams::default`]),
    /// all latches 0, all plastic synapses low, all neurons on τ2 and at rest, time 0.
    pub fn new(seed: u64, cfg: ChipConfig) -> Self {
        let params = PhysicalParams::default();
        let biases = params.to_biases();
        let mm = ChipMismatch::draw(seed, cfg.mismatch);
        let consts = per_neuron(|n| NeuronConsts::new(&params, &mm, n));
        Chip {
            seed,
            cfg,
            biases,
            params,
            mm,
            consts,
            state: per_neuron(|_| NeuronState::rest(0)),
            stp: vec![0; 65536],
            ltp: vec![0; 65536],
            plastic: PlasticArray::new(),
            fan_stp: per_neuron(|_| Vec::new()),
            fan_ltp: per_neuron(|_| Vec::new()),
            inputs: per_neuron(|_| 0),
            exc_bound: per_neuron(|_| ([0.0; 5], u64::MAX)),
            fan_dirty: false,
            pending: per_neuron(|_| Pending::default()),
            push_fast: per_neuron(PushFast::disarmed),
            push_armed: Vec::new(),
            train_hits: per_neuron(|_| 0),
            train_multi: Vec::new(),
            train_rest: Vec::new(),
            train_spikes: Vec::new(),
            awake: per_neuron(|_| Awake::Asleep),
            active: Vec::new(),
            parked: Vec::new(),
            #[cfg(test)]
            no_park: false,
            #[cfg(test)]
            parks: 0,
            wake: BinaryHeap::new(),
            spikes: Vec::new(),
            out_events: Vec::new(),
            now: 0,
        }
    }

    /// The chip seed.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// The configuration.
    pub fn config(&self) -> &ChipConfig {
        &self.cfg
    }

    /// Current time in µs.
    pub fn now_us(&self) -> u64 {
        self.now * TICK_US
    }

    /// The bias currents (A, by id) as last programmed.
    pub fn biases(&self) -> &[f64; BIAS_COUNT] {
        &self.biases
    }

    /// The physical parameters the biases read as.
    pub fn params(&self) -> &PhysicalParams {
        &self.params
    }

    // ---------------------------------------------------------------- programming

    /// Apply one typed AER word at the current time. Stimulus words spike now; monitor,
    /// multiplexer and reset-line words are accepted and have no effect on the dynamics.
    pub fn apply(&mut self, word: AerWord) -> Result<(), EmuError> {
        match word {
            AerWord::Stimulus { row, neuron } => self.push_stimulus(Stimulus {
                t_us: self.now_us(),
                addr: u32::from(row) * 256 + u32::from(neuron),
            }),
            AerWord::StpLatch {
                latch,
                value,
                pre,
                post,
            } => {
                self.write_stp_latch(latch, value, pre, post);
                Ok(())
            }
            AerWord::LtpLatch {
                latch,
                value,
                pre,
                post,
            } => {
                self.write_ltp_latch(latch, value, pre, post);
                Ok(())
            }
            AerWord::LtpState { high, pre, post } => {
                self.write_ltp_state(high, pre, post);
                Ok(())
            }
            AerWord::SetTau1 { neuron } => {
                self.set_tau1(neuron);
                Ok(())
            }
            AerWord::ResetTau2Assert => {
                self.reset_tau2();
                Ok(())
            }
            AerWord::Bias { id, .. } => match word.bias_current() {
                Some(i) => self.set_bias(id, i),
                // SSP/SSN: reference settings of the bias generator, not modelled.
                None => Ok(()),
            },
            AerWord::MonitorSynapse { .. }
            | AerWord::MonitorDpi { .. }
            | AerWord::ResetAssert
            | AerWord::ResetDeassert
            | AerWord::ResetTau2Deassert
            | AerWord::MonitorMembrane { .. }
            | AerWord::Mux { .. } => Ok(()),
        }
    }

    /// Decode and apply one raw 32-bit word (as replayed from NCSRobotLib traffic).
    pub fn apply_raw(&mut self, word: u32) -> Result<(), EmuError> {
        let w = AerWord::decode(word).map_err(|error| EmuError::Decode { word, error })?;
        self.apply(w)
    }

    /// Write one latch of the non-plastic synapse (row 256 + pre of neuron post).
    pub fn write_stp_latch(&mut self, latch: StpLatch, value: bool, pre: u8, post: u8) {
        let idx = usize::from(post) * 256 + usize::from(pre);
        let bit = 1u8 << latch.index();
        if value {
            self.stp[idx] |= bit;
        } else {
            self.stp[idx] &= !bit;
        }
        // The polarity and weight latches enter `exc_bound` too.
        self.fan_dirty = true;
    }

    /// Write one latch of the plastic synapse (row pre of neuron post).
    pub fn write_ltp_latch(&mut self, latch: LtpLatch, value: bool, pre: u8, post: u8) {
        let idx = usize::from(post) * 256 + usize::from(pre);
        let bit = 1u8 << latch.index();
        if value {
            self.ltp[idx] |= bit;
        } else {
            self.ltp[idx] &= !bit;
        }
        if latch == LtpLatch::Connect {
            self.fan_dirty = true;
        }
    }

    /// Write the digital weight state of a plastic synapse (w = 1 or 0).
    pub fn write_ltp_state(&mut self, high: bool, pre: u8, post: u8) {
        let idx = usize::from(post) * 256 + usize::from(pre);
        self.plastic.write_state(idx, high, self.now);
    }

    /// Switch `neuron` to leak bias τ1.
    pub fn set_tau1(&mut self, neuron: u8) {
        self.state[usize::from(neuron)].sel = 1;
        self.wake_now(neuron);
    }

    /// Put every neuron back on leak bias τ2.
    pub fn reset_tau2(&mut self) {
        for s in self.state.iter_mut() {
            s.sel = 0;
        }
    }

    /// Program bias `id` to `current` A (the current a bias word's coarse/fine code gives).
    pub fn set_bias(&mut self, id: u8, current: f64) -> Result<(), EmuError> {
        let i = usize::from(id);
        if i >= BIAS_COUNT {
            return Err(EmuError::BadBiasId(id));
        }
        let mut b = self.biases;
        b[i] = current;
        self.set_biases(&b)
    }

    /// Program all 67 biases at once (currents in A by id).
    pub fn set_biases(&mut self, b: &[f64; BIAS_COUNT]) -> Result<(), EmuError> {
        let params = PhysicalParams::from_biases(b)?;
        self.biases = *b;
        self.params = params;
        for n in 0..NEURONS {
            self.consts[n] = NeuronConsts::rebuild(&self.params, &self.mm, n, &mut self.consts[n]);
        }
        // Weights, gains and refractory periods enter `exc_bound`.
        self.fan_dirty = true;
        // A bias change can move the rest point (I_dc): let every neuron re-check.
        for n in 0..NEURONS {
            self.wake_now(n as u8);
        }
        Ok(())
    }

    /// Freeze (false) or resume (true) learning in the plastic array.
    pub fn set_learning(&mut self, on: bool) {
        let (l, mm) = (&self.params.learn, &self.mm);
        self.plastic
            .set_learning(on, self.now, |idx| SynParams::new(l, &mm.ltp[idx]));
    }

    /// Whether learning is on.
    pub fn learning(&self) -> bool {
        self.plastic.learning()
    }

    // ---------------------------------------------------------------- read-out

    /// Debug read-out of a plastic synapse: its analog state w ∈ [0, 1] now.
    pub fn plastic_weight(&self, pre: u8, post: u8) -> f64 {
        let idx = usize::from(post) * 256 + usize::from(pre);
        self.plastic.weight(idx, self.now, &self.syn_params(idx))
    }

    /// Debug read-out of a plastic synapse's digital state (w > θ_w).
    pub fn plastic_state(&self, pre: u8, post: u8) -> bool {
        let idx = usize::from(post) * 256 + usize::from(pre);
        let p = self.syn_params(idx);
        self.plastic.weight(idx, self.now, &p) > p.theta_w
    }

    fn syn_params(&self, idx: usize) -> SynParams {
        SynParams::new(&self.params.learn, &self.mm.ltp[idx])
    }

    /// The full dynamic state of `neuron` (debugging and white-box tests).
    pub fn neuron_state(&self, neuron: u8) -> &NeuronState {
        &self.state[usize::from(neuron)]
    }

    /// Membrane current I_mem of `neuron` (A) at its own time.
    pub fn membrane(&self, neuron: u8) -> f64 {
        self.state[usize::from(neuron)].x
    }

    /// Current of DPI `k` (0 NPDPIE .. 4 VDPII) of `neuron` (A) at its own time.
    pub fn dpi_current(&self, neuron: u8, k: usize) -> f64 {
        self.state[usize::from(neuron)].dpi[k.min(4)].i
    }

    /// Soma integration steps taken so far by all neurons (statistics for the benchmarks).
    pub fn soma_steps(&self) -> u64 {
        self.state.iter().map(|s| s.steps).sum()
    }

    /// Rejected step attempts of the fast integrator so far (statistics for the benchmarks).
    pub fn rejected_steps(&self) -> u64 {
        self.state.iter().map(|s| s.rejects).sum()
    }

    /// Calcium of `neuron` now (A).
    pub fn calcium(&self, neuron: u8) -> f64 {
        let n = usize::from(neuron);
        self.state[n].ca_at(&self.consts[n], self.now)
    }

    /// The slow spike-based read-out of the plastic array, as a host must do it on the real
    /// chip (which has no digital read-back of the weight states): for each requested row
    /// (pre-synaptic index j), every neuron gets a 1 kHz burst of 150 ms on its plastic row j
    /// while a common sub-threshold current I_dc = [`READOUT_DC`] is on; a neuron whose synapse
    /// j is high then fires (≥ 3 spikes), one with a low synapse stays silent.
    ///
    /// Learning is frozen and the connect latches of both arrays are cleared during the
    /// read-out (on a chip: 2 × 65536 latch words before and after), then everything is
    /// restored, including the biases; the membrane and synaptic state and the chip clock are
    /// not (the read-out takes 0.47 s of chip time per row). Returns one 256-entry row of
    /// states per requested row, in request order.
    pub fn read_plastic_by_spikes(&mut self, rows: &[u8]) -> Result<Vec<Vec<bool>>, EmuError> {
        let saved_biases = self.biases;
        let saved_learning = self.learning();
        let saved_stp = self.stp.clone();
        let saved_ltp = self.ltp.clone();
        self.set_learning(false);
        for b in self.stp.iter_mut() {
            *b &= !stp_bit::CONNECT;
        }
        for b in self.ltp.iter_mut() {
            *b &= !1;
        }
        self.fan_dirty = true;
        self.set_bias(bias::id::IF_DC_P, READOUT_DC)?;
        let mut result = Vec::with_capacity(rows.len());
        let mut out = Vec::new();
        for &row in rows {
            let t0 = self.now_us() + 50_000;
            let t1 = t0 + 150_000;
            self.run_until(t0, &mut out);
            for n in 0..NEURONS as u32 {
                self.push_stimuli(regular_train(u32::from(row) * 256 + n, 1000.0, 0.0, t0, t1))?;
            }
            out.clear();
            self.run_until(t1 + 20_000, &mut out);
            let mut counts = vec![0u32; NEURONS];
            for e in &out {
                counts[usize::from(e.neuron)] += 1;
            }
            result.push(counts.iter().map(|&c| c >= 3).collect());
            out.clear();
            self.run_until(t1 + 270_000, &mut out);
        }
        self.stp = saved_stp;
        self.ltp = saved_ltp;
        self.fan_dirty = true;
        self.set_biases(&saved_biases)?;
        self.set_learning(saved_learning);
        Ok(result)
    }

    // ---------------------------------------------------------------- running

    /// Queue one stimulus. It must not be earlier than the chip's time.
    #[inline]
    pub fn push_stimulus(&mut self, s: Stimulus) -> Result<(), EmuError> {
        if s.addr >= STIMULUS_END {
            return Err(EmuError::BadAddress(s.addr));
        }
        let tick = tick_of(s.t_us);
        if tick < self.now {
            return Err(EmuError::InThePast {
                t_us: s.t_us,
                now_us: self.now_us(),
            });
        }
        self.enqueue(tick, s.addr);
        Ok(())
    }

    /// Queues a checked stimulus (address below `STIMULUS_END`, tick not in the past).
    #[inline]
    fn enqueue(&mut self, tick: u64, addr: u32) {
        let n = (addr % 256) as usize;
        let front = self.pending[n].push(tick, (addr / 256) as u16);
        self.wake_for(n, tick, front);
    }

    /// After a push into neuron `n`'s queue at `tick`: if that made the queue's front
    /// (`front`) and the neuron sleeps, a wake-up entry for it. (A sleeping neuron already
    /// has one at or before its queue's front.)
    #[inline]
    fn wake_for(&mut self, n: usize, tick: u64, front: bool) {
        if front && self.awake[n] == Awake::Asleep {
            self.wake.push(Reverse((tick, n as u8)));
        }
    }

    /// Queue stimuli given as `(t_us, addr)` pairs (the closed loop's form), in order, as
    /// [`Self::push_stimulus`] one by one; stops at the first one it rejects (those before it
    /// stay queued).
    ///
    /// The closed loop's regular trains (the learning probe inhibits ≈ 70 neurons at 5 kHz:
    /// 25 inputs per neuron and 5 ms slice, interleaved over the neurons) make most inputs
    /// the next one of their neuron's back train, which [`Pending::push`] takes in its common
    /// case. Here such an input is recognised by its µs time and address alone
    /// ([`PushFast`]: no range test, no tick division) and only counted; the count goes into
    /// the queue in one [`Pending::extend_back`] before anything else touches that neuron's
    /// queue and at the end of the call, so the queues and wake-ups are exactly those of
    /// single pushes.
    pub fn push_events(&mut self, events: &[(u64, u32)]) -> Result<(), EmuError> {
        let r = self.push_events_inner(events);
        for &n in &self.push_armed {
            let n = usize::from(n);
            let f = &mut self.push_fast[n];
            self.pending[n].extend_back(f.room - f.left);
            *f = PushFast::disarmed(n);
        }
        self.push_armed.clear();
        r
    }

    /// [`Self::push_events`] up to the final flush of the shortcut counts.
    #[inline]
    fn push_events_inner(&mut self, events: &[(u64, u32)]) -> Result<(), EmuError> {
        // One range test instead of two: `tick_of(t_us) >= now` exactly if `t_us >= lo`
        // (⌈t/10⌉ ≥ now ⟺ t > 10 (now − 1)), and `t_us + 9` does not overflow if also
        // `t_us − lo <= span`; then the tick is `(t_us + 9) / 10` (as in `tick_of`).
        let lo = (self.now * TICK_US).saturating_sub(TICK_US - 1);
        let span = u64::MAX - (TICK_US - 1) - lo;
        // The shortcut is armed only for a train whose next input may come in this call
        // (the closed loop's events are in time order; if they are not, an input only
        // misses the shortcut).
        let last_us = events.last().map_or(0, |e| e.0);
        for &(t_us, addr) in events {
            let n = (addr % 256) as usize;
            let f = &mut self.push_fast[n];
            // An armed key is a checked address of neuron `n`, a disarmed one belongs to
            // another neuron, so a match is the armed train's next input: its tick is that
            // train's next, later than every input queued (so not in the past).
            if t_us == f.next_us && addr == f.key {
                f.next_us += f.period_us;
                f.left -= 1;
                if f.left == 0 {
                    f.key = PushFast::disarmed(n).key;
                }
                continue;
            }
            // Anything else: the counted inputs go into the queue first (a disarmed entry
            // has no room).
            if f.room > 0 {
                self.pending[n].extend_back(f.room - f.left);
                *f = PushFast::disarmed(n);
            }
            if addr >= STIMULUS_END || t_us.wrapping_sub(lo) > span {
                // Rejected, or the tick needs `div_ceil`: the checked path.
                self.push_stimulus(Stimulus { t_us, addr })?;
                continue;
            }
            #[allow(clippy::manual_div_ceil)]
            let tick = (t_us + (TICK_US - 1)) / TICK_US;
            self.enqueue(tick, addr);
            // Arm the shortcut if this input is now the last of a train its next input
            // extends: that input is `period` ticks, i.e. exactly `10 period` µs, later
            // (⌈(t + 10 p)/10⌉ = ⌈t/10⌉ + p).
            let row = (addr / 256) as u16;
            if let Some((period, room)) = self.pending[n].back_after(tick, row) {
                // `period < 2^32` and `room < 2^16`: below 2^63 µs `next_us` cannot overflow.
                let period_us = period * TICK_US;
                if t_us < 1 << 63 && t_us + period_us <= last_us {
                    self.push_fast[n] = PushFast {
                        next_us: t_us + period_us,
                        period_us,
                        key: addr,
                        room,
                        left: room,
                    };
                    self.push_armed.push(n as u8);
                }
            }
        }
        Ok(())
    }

    /// Queue a slice's stimuli given as regular trains: exactly what [`Self::push_events`]
    /// on their expanded form ([`StimulusTrains::expand`]) does (the same queues, wake-ups
    /// and result), without expanding them where no input is rejected.
    ///
    /// Neurons are independent here: a push reads and writes only its neuron's queue, and
    /// adds to the wake-up heap, whose pops depend only on its contents (`(tick, neuron)`
    /// pairs), not on the order they came in. So each neuron gets its own inputs in the
    /// expanded form's order, neuron after neuron. A neuron reached by exactly one (train,
    /// target) pair gets the train as one run (as [`Self::push_segment`] gives it). A neuron reached by
    /// several (two trains, or two targets of one, into it: their interleaving matters) gets
    /// their runs merged in the expanded order ([`Self::push_merged`]). If any input would be
    /// rejected (bad address, in the past) the whole slice goes the expanded way, which
    /// stops at the first one in event order.
    pub fn push_trains(&mut self, s: &StimulusTrains) -> Result<(), EmuError> {
        let lo = (self.now * TICK_US).saturating_sub(TICK_US - 1);
        // Count the (train, target) pairs per neuron, and check that no input is rejected
        // (`first_us >= lo`: no tick in the past; times below 2^62 µs: no overflow below).
        let mut checked = true;
        for (t, targets) in s.iter() {
            let last = u64::from(t.count - 1)
                .checked_mul(t.period_us)
                .and_then(|d| d.checked_add(t.first_us));
            checked &= t.first_us >= lo && last.is_some_and(|l| l < 1 << 62);
            for &a in targets {
                checked &= a < STIMULUS_END;
                self.train_hits[(a % 256) as usize] += 1;
            }
        }
        if !checked {
            for (_, targets) in s.iter() {
                for &a in targets {
                    self.train_hits[(a % 256) as usize] = 0;
                }
            }
            let (mut ev, mut spikes) = (
                std::mem::take(&mut self.train_rest),
                std::mem::take(&mut self.train_spikes),
            );
            ev.clear();
            s.expand_with(&mut ev, &mut spikes);
            let r = self.push_events(&ev);
            (self.train_rest, self.train_spikes) = (ev, spikes);
            return r;
        }
        // A neuron with one pair gets its run now (its count goes back to 0); the pairs of
        // the others are kept, in the expanded form's order at equal times (train, then
        // target), for the merge.
        let mut multi = std::mem::take(&mut self.train_multi);
        for (i, (t, targets)) in s.iter().enumerate() {
            // [`Self::push_segment`] of the whole train, its tests once per train.
            let whole = whole_ticks(t.period_us, t.count);
            let (tick, period) = (tick_of(t.first_us), t.period_us / TICK_US);
            for &a in targets {
                let n = (a % 256) as usize;
                if self.train_hits[n] == 1 {
                    self.train_hits[n] = 0;
                    let row = (a / 256) as u16;
                    if whole {
                        let front = self.pending[n].push_run(tick, row, period, t.count);
                        self.wake_for(n, tick, front);
                    } else {
                        self.push_each(n, row, t.first_us, t.period_us, t.count);
                    }
                } else {
                    multi.push((n as u8, i as u32, a));
                }
            }
        }
        if !multi.is_empty() {
            // Stable: each neuron's pairs stay in the expanded form's order.
            multi.sort_by_key(|e| e.0);
            for group in multi.chunk_by(|a, b| a.0 == b.0) {
                let n = usize::from(group[0].0);
                self.train_hits[n] = 0;
                self.push_merged(n, s, group);
            }
            multi.clear();
        }
        self.train_multi = multi;
        Ok(())
    }

    /// `count` checked inputs into neuron `n`'s synapse row `row` at `t_us + k · period_us`,
    /// as [`Self::enqueue`] one by one: one [`Pending::push_run`] if the µs period is whole
    /// ticks (`10 p` µs: the ticks `⌈t/10⌉ + k p` are then regular too; the run's later
    /// inputs never make a new front, so its wake-up is the first one's), else input by input.
    #[inline(always)]
    fn push_segment(&mut self, n: usize, row: u16, t_us: u64, period_us: u64, count: u32) {
        if whole_ticks(period_us, count) {
            let tick = tick_of(t_us);
            let front = self.pending[n].push_run(tick, row, period_us / TICK_US, count);
            self.wake_for(n, tick, front);
        } else {
            self.push_each(n, row, t_us, period_us, count);
        }
    }

    /// [`Self::push_segment`] of a period that is not whole ticks: input by input.
    #[inline(never)]
    fn push_each(&mut self, n: usize, row: u16, t_us: u64, period_us: u64, count: u32) {
        for k in 0..u64::from(count) {
            let tick = tick_of(t_us + k * period_us);
            let front = self.pending[n].push(tick, row);
            self.wake_for(n, tick, front);
        }
    }

    /// Neuron `n`'s inputs from the pairs `group` (neuron, train index, address; in the
    /// expanded form's order at equal times: by train, then target) of slice `s`, in the
    /// expanded order.
    ///
    /// Where every pair's times strictly increase (a period > 0, or one spike) the pairs'
    /// runs are merged: each maximal stretch of one pair's inputs before every other pair's
    /// next one is one [`Self::push_segment`]. Otherwise (a train of several spikes at one
    /// time, whose targets interleave spike by spike), or beyond [`MERGE_MAX`] pairs (a train
    /// split into many short ones), the neuron's part of the expansion is built and pushed
    /// input by input.
    fn push_merged(&mut self, n: usize, s: &StimulusTrains, group: &[(u8, u32, u32)]) {
        let m = group.len();
        let rising = group.iter().all(|&(_, i, _)| {
            let (t, _) = s.train(i as usize);
            t.count == 1 || t.period_us > 0
        });
        if m > MERGE_MAX || !rising {
            self.push_expanded(n, s, group);
            return;
        }
        // Per pair its next input's time and how many are left.
        let mut next = [0u64; MERGE_MAX];
        let mut left = [0u32; MERGE_MAX];
        for (p, &(_, i, _)) in group.iter().enumerate() {
            let (t, _) = s.train(i as usize);
            (next[p], left[p]) = (t.first_us, t.count);
        }
        loop {
            // The pair with the earliest next input (equal times: the first pair, i.e. the
            // earlier train, or the earlier target of the same train).
            let mut p = usize::MAX;
            for q in 0..m {
                if left[q] > 0 && (p == usize::MAX || next[q] < next[p]) {
                    p = q;
                }
            }
            if p == usize::MAX {
                return;
            }
            // Its inputs go first while they are before every other pair's next input (at
            // the same time as an earlier pair's: none, that one would be first; as a later
            // pair's: they come first).
            let mut bound = u64::MAX;
            for q in 0..m {
                if q != p && left[q] > 0 {
                    bound = bound.min(next[q] + u64::from(q > p));
                }
            }
            let (t, _) = s.train(group[p].1 as usize);
            let k = match t.period_us {
                // One spike (its period is 0).
                0 => 1,
                d => left[p].min((bound - next[p]).div_ceil(d).min(u64::from(u32::MAX)) as u32),
            };
            let row = (group[p].2 / 256) as u16;
            self.push_segment(n, row, next[p], t.period_us, k);
            next[p] += u64::from(k) * t.period_us;
            left[p] -= k;
        }
    }

    /// [`Self::push_merged`]'s general case: neuron `n`'s part of the expanded form
    /// ([`StimulusTrains::expand_with`] restricted to the pairs `group`), pushed input by
    /// input.
    #[cold]
    fn push_expanded(&mut self, n: usize, s: &StimulusTrains, group: &[(u8, u32, u32)]) {
        // (time, first pair of the spike's train): the trains' spikes sorted by (time,
        // train), as the expansion sorts them (the first pairs are in train order).
        let mut spikes = std::mem::take(&mut self.train_spikes);
        spikes.clear();
        for (p, &(_, i, _)) in group.iter().enumerate() {
            if p > 0 && group[p - 1].1 == i {
                continue;
            }
            let (t, _) = s.train(i as usize);
            spikes.extend((0..u64::from(t.count)).map(|k| (t.first_us + k * t.period_us, p)));
        }
        spikes.sort_unstable();
        for &(t_us, first) in &spikes {
            let tick = tick_of(t_us);
            let i = group[first].1;
            for &(_, _, a) in group[first..].iter().take_while(|e| e.1 == i) {
                let front = self.pending[n].push(tick, (a / 256) as u16);
                self.wake_for(n, tick, front);
            }
        }
        self.train_spikes = spikes;
    }

    /// Queue many stimuli (any order).
    pub fn push_stimuli(&mut self, s: impl IntoIterator<Item = Stimulus>) -> Result<(), EmuError> {
        for x in s {
            self.push_stimulus(x)?;
        }
        Ok(())
    }

    /// Wake neuron `n` if it sleeps: a sleeping neuron is stationary, so it is brought to
    /// the present and goes into `active`.
    #[inline]
    fn wake_now(&mut self, n: u8) {
        let i = usize::from(n);
        if self.awake[i] == Awake::Asleep {
            self.awake[i] = Awake::Active;
            self.state[i].t = self.state[i].t.max(self.now);
            self.active.push(n);
        }
    }

    fn rebuild_fanout(&mut self) {
        for f in self.fan_stp.iter_mut().chain(self.fan_ltp.iter_mut()) {
            f.clear();
        }
        self.inputs.iter_mut().for_each(|x| *x = 0);
        for post in 0..NEURONS {
            for pre in 0..NEURONS {
                let idx = post * 256 + pre;
                if self.stp[idx] & stp_bit::CONNECT != 0 {
                    self.fan_stp[pre].push(post as u8);
                    self.inputs[post] |= in_flag::FAN;
                    if self.stp[idx] & stp_bit::EXC != 0 {
                        self.inputs[post] |= in_flag::EXC;
                    }
                }
                if self.ltp[idx] & 1 != 0 {
                    self.fan_ltp[pre].push(post as u8);
                    self.inputs[post] |= in_flag::FAN | in_flag::EXC | in_flag::LTP;
                }
            }
        }
        for post in 0..NEURONS {
            self.exc_bound[post] = self.exc_bound_of(post);
        }
        self.fan_dirty = false;
    }

    /// [`Chip::exc_bound`] of neuron `post` (the latches and constants as they are now).
    fn exc_bound_of(&self, post: usize) -> ([f64; 5], u64) {
        let c = &self.consts[post];
        let rise = |k: usize| c.gain[k] * (1.0 - c.decay_pow(k, c.pulse[k]));
        let (mut npdpie, mut pdpie, mut gap) = (0.0, 0.0, u64::MAX);
        for pre in 0..NEURONS {
            let idx = post * 256 + pre;
            let bits = self.stp[idx];
            let exc = bits & stp_bit::CONNECT != 0 && bits & stp_bit::EXC != 0;
            let ltp = self.ltp[idx] & 1 != 0;
            if exc {
                npdpie += stp_weight(bits, &self.mm.stp[idx], &self.params);
            }
            if ltp {
                pdpie += self.syn_params(idx).i_w_high;
            }
            if exc || ltp {
                gap = gap.min(self.consts[pre].n_ref.saturating_add(1));
            }
        }
        ([rise(0) * npdpie, 0.0, rise(2) * pdpie, 0.0, 0.0], gap)
    }

    /// Run until `t_us` (µs), appending output spikes in time order (ties by neuron).
    pub fn run_until(&mut self, t_us: u64, out: &mut Vec<OutEvent>) {
        if self.fan_dirty {
            self.rebuild_fanout();
        }
        let end = t_us / TICK_US;
        let (fast, substeps) = match self.cfg.integrator {
            Integrator::Fast(tol) => (Some(tol), 1),
            Integrator::Reference => (None, 1),
            Integrator::ReferenceSub(k) => (None, k),
        };
        let win = match fast {
            None => 1,
            Some(_) => self.cfg.window_ticks.max(1),
        };
        // The cap on a recurrent post's step (a power of two not above the window).
        let cap_level = (63 - win.leading_zeros() as usize).min(LEVELS - 1);
        let run = RunParams {
            end,
            cap: 1 << cap_level,
            fast,
            substeps,
            record: if fast.is_some() { in_flag::LTP } else { 0 },
        };
        let first = out.len();
        while self.now < end {
            let w_end = (self.now + win).min(end);
            // In the last window every neuron ends past the end: nothing to skip after it.
            let park = w_end < end;
            #[cfg(test)]
            let park = park && !self.no_park;
            while let Some(&Reverse((tick, n))) = self.wake.peek() {
                if tick >= w_end {
                    break;
                }
                self.wake.pop();
                self.wake_now(n);
            }
            self.spikes.clear();
            // The order of the neurons does not matter (it need not be canonical): a
            // neuron's window reads and writes only its own state, queue and plastic
            // synapses, and the window's spikes are sorted by (tick, neuron) before they go
            // out (`deliver_spikes`).
            // The list out of `self` while the loop runs (nothing in it but the loop touches
            // the list): its pointer and length stay in registers instead of being loaded
            // again after every `advance` (−0.15 M instructions per simulated s, learning
            // replay; −0.13 M, sweep).
            let mut active = std::mem::take(&mut self.active);
            let mut k = 0;
            while k < active.len() {
                let n = usize::from(active[k]);
                // A neuron already past this window with nothing due (a robust floor step
                // goes to the end of the run) has nothing to do: skip the call (exactly what
                // `advance` would do; a recorded neuron still starts its window record).
                let inputs = self.inputs[n];
                let idle = self.idle(n, inputs, w_end);
                if !idle {
                    self.advance(n, inputs, w_end, &run);
                }
                // Past the window either way (`advance` returns only there).
                let st = &self.state[n];
                if st.quiescent(&self.consts[n]) {
                    self.awake[n] = Awake::Asleep;
                    if let Some(tick) = self.pending[n].front_tick() {
                        self.wake.push(Reverse((tick, n as u8)));
                    }
                    active.swap_remove(k);
                } else if park && st.t >= end && (idle || self.idle(n, inputs, w_end)) {
                    // Idle in every later window of this run too, and not quiescent in
                    // them: its state, time and queue front stay as they are (a recurrent
                    // spike that reaches it takes it back into `active`, see `recurrent`;
                    // one queued is later than its time), so each would skip it and find
                    // it awake again. Out of the loop until the end of the run (−0.09 M
                    // instructions per simulated s, learning replay; −0.02 M, sweep; parking
                    // in the last window too cost +0.02 M and +0.11 M).
                    #[cfg(test)]
                    {
                        self.parks += 1;
                    }
                    self.awake[n] = Awake::Parked;
                    self.parked.push(n as u8);
                    active.swap_remove(k);
                } else {
                    k += 1;
                }
            }
            self.active = active;
            self.now = w_end;
            if !self.spikes.is_empty() {
                self.deliver_spikes(out);
            }
        }
        for &n in &self.parked {
            let i = usize::from(n);
            if self.awake[i] == Awake::Parked {
                self.awake[i] = Awake::Active;
                self.active.push(n);
            }
        }
        self.parked.clear();
        // A neuron's last step in a window may end after the window, so its spike can come
        // out one window early; restore the global time order.
        out[first..].sort_unstable();
    }

    /// Whether neuron `n` (its input flags `inputs`) has nothing to do in a window that ends
    /// at `w_end`: already past it (a robust floor step goes to the end of the run), nothing
    /// due, and no membrane record to start (`advance` would return at once).
    #[inline]
    fn idle(&self, n: usize, inputs: u8, w_end: u64) -> bool {
        let t = self.state[n].t;
        t >= w_end && inputs & in_flag::LTP == 0 && self.pending[n].next_tick() > t
    }

    /// Advance neuron `n` (its input flags `inputs`) to `w_end` (possibly beyond it by less
    /// than one step), delivering its queued stimuli on the way.
    fn advance(&mut self, n: usize, inputs: u8, w_end: u64, run: &RunParams) {
        let c = &self.consts[n];
        let st = &mut self.state[n];
        if st.t < self.now {
            st.t = self.now;
        }
        // The neuron's flags and the run's parameters read once: the loop below writes the
        // state through a pointer the compiler cannot prove apart from these, so it would
        // load them again in every step.
        let (fan_in, exc_in) = (inputs & in_flag::FAN != 0, inputs & in_flag::EXC != 0);
        let RunParams {
            end,
            cap: cap_ticks,
            fast,
            substeps,
            record,
        } = *run;
        let record = inputs & record != 0;
        if record {
            st.hist_start(self.now);
        }
        // The tick of the queue's earliest input. The queue does not change in a step, so
        // after a step that ends before it nothing is due, and the queue is not asked again
        // (0 at the start: ask). With `take_due_or_next` and the reused `next_stop` below:
        // −0.12 M instructions per simulated s, learning replay; −0.22 M, sweep. (Borrowing
        // the queue, `stp`, `exc_bound` and the time once here cost +0.24 M and +0.29 M, the
        // queue alone −0.04 M and +0.01 M: not kept.)
        let mut next_ev = 0;
        loop {
            if st.t >= next_ev {
                next_ev = loop {
                    match self.pending[n].take_due_or_next(st.t) {
                        Ok((tick, row, period, count)) => deliver(
                            st,
                            c,
                            n,
                            row,
                            (tick, period, count),
                            &self.stp,
                            &self.mm,
                            &self.params,
                            &mut self.plastic,
                        ),
                        Err(next) => break next,
                    }
                };
            }
            if st.t >= w_end {
                return;
            }
            if st.quiescent(c) {
                st.t = next_ev.min(w_end);
                continue;
            }
            let spike = match fast {
                None => st.step_reference_sub(c, substeps).then_some(st.t),
                Some(tol) => {
                    let cap = if fan_in { st.t + cap_ticks } else { u64::MAX };
                    let limit = next_ev.min(cap).min(end.max(st.t + 1));
                    // A soma at the floor may pass inhibitory inputs in one step.
                    let stop = cap.min(end.max(st.t + 1)).min(w_end.max(st.t + 1));
                    // At the floor whatever recurrent spikes come: no window cap, one step
                    // to the end of the run or the next input that is not inhibitory.
                    // (`long`, if asked, also gives the floor step's stop below: the first
                    // such input before `stop <= end.max(st.t + 1)` is `long.min(stop)`.)
                    let mut long_stop = None;
                    if st.x <= I_0 && st.t >= st.free && exc_in && st.t >= st.robust_retry {
                        let long = self.pending[n]
                            .next_stop(end.max(st.t + 1), |row| inhibitory(&self.stp, n, row));
                        // Spikes not yet delivered are at or after the window start, so
                        // each pre adds at most (long − now)/gap + 1 of them.
                        let (unit, gap) = &self.exc_bound[n];
                        let most = ((long - self.now) / gap + 1) as f64;
                        let extra = unit.map(|u| u * most);
                        if long > stop && st.step_robust(c, long, &extra) {
                            if record {
                                st.hist_push(c, None);
                            }
                            continue;
                        }
                        // A failed proof changes nothing but the retry tick.
                        long_stop = Some(long.min(stop));
                    }
                    let pinned = if st.t < st.free {
                        // Refractory: every input only moves the DPIs, and a late recurrent
                        // spike needs no catch-up of the soma, so the period needs no window
                        // cap either: one step to its end (not past this run).
                        st.free.min(end.max(st.t + 1)).max(limit)
                    } else if st.x <= I_0 {
                        let next = match long_stop {
                            Some(next) => next,
                            None => {
                                // Only inhibitory recurrent inputs: no window cap at the floor.
                                let stop = if exc_in { stop } else { end.max(st.t + 1) };
                                self.pending[n].next_stop(stop, |row| inhibitory(&self.stp, n, row))
                            }
                        };
                        next.max(limit)
                    } else {
                        limit
                    };
                    st.step_fast_pinned(c, limit, pinned, &tol)
                }
            };
            if record {
                st.hist_push(c, spike);
            }
            if let Some(t) = spike {
                self.spikes.push((t, n as u8));
            }
        }
    }

    /// Emit this window's spikes and send them through the connect latches.
    fn deliver_spikes(&mut self, out: &mut Vec<OutEvent>) {
        let mut spikes = std::mem::take(&mut self.spikes);
        spikes.sort_unstable();
        for &(t, pre) in &spikes {
            out.push(OutEvent {
                t_us: t * TICK_US,
                neuron: pre,
            });
            let p = usize::from(pre);
            for j in 0..self.fan_stp[p].len() {
                let post = self.fan_stp[p][j];
                self.recurrent(post, 256 + u16::from(pre), t);
            }
            for j in 0..self.fan_ltp[p].len() {
                let post = self.fan_ltp[p][j];
                self.recurrent(post, u16::from(pre), t);
            }
        }
        self.spikes = spikes;
    }

    fn recurrent(&mut self, post: u8, row: u16, t: u64) {
        let n = usize::from(post);
        match self.awake[n] {
            Awake::Asleep => self.wake_now(post),
            Awake::Parked => {
                // Its state changes now: back to the per-window tests.
                self.awake[n] = Awake::Active;
                self.active.push(post);
            }
            Awake::Active => {}
        }
        if self.state[n].t < t {
            // The spike lies ahead of the post (the pre's last step ended past the window):
            // queue it like a stimulus of the same synapse row, delivered on time.
            self.pending[n].push(t, row);
            return;
        }
        let st = &mut self.state[n];
        deliver(
            st,
            &self.consts[n],
            n,
            row,
            (t, 0, 1),
            &self.stp,
            &self.mm,
            &self.params,
            &mut self.plastic,
        );
    }
}

/// Whether `count` inputs `period_us` apart fall on ticks `period_us / 10` apart (one input,
/// or a period of whole ticks: `⌈(t + 10 p k)/10⌉ = ⌈t/10⌉ + p k`).
#[inline]
fn whole_ticks(period_us: u64, count: u32) -> bool {
    count == 1 || (period_us > 0 && period_us.is_multiple_of(TICK_US))
}

/// The tick a stimulus at `t_us` is delivered at: the first at or after it, `⌈t_us / 10⌉`.
/// The same value as `t_us.div_ceil(TICK_US)`, in fewer instructions (one add instead of
/// the remainder test) where `t_us + 9` does not overflow.
#[inline]
fn tick_of(t_us: u64) -> u64 {
    match t_us.checked_add(TICK_US - 1) {
        #[allow(clippy::manual_div_ceil)]
        Some(u) => u / TICK_US,
        None => t_us.div_ceil(TICK_US),
    }
}

/// Regular spike train addresses for one synapse: `count` spikes at `rate_hz` from `t0_us`
/// with phase `phase` ∈ [0, 1) of a period (times rounded to µs).
pub fn regular_train(addr: u32, rate_hz: f64, phase: f64, t0_us: u64, t1_us: u64) -> Vec<Stimulus> {
    let period = 1e6 / rate_hz;
    let mut v = Vec::new();
    let mut k = 0u64;
    loop {
        let t = t0_us as f64 + (phase + k as f64) * period;
        if t >= t1_us as f64 {
            break;
        }
        v.push(Stimulus {
            t_us: t.round() as u64,
            addr,
        });
        k += 1;
    }
    v
}

/// The bias id table, re-exported for users of [`Chip::set_bias`].
pub use bias::id as bias_id;

impl Chip {
    /// Runs to `until_us` and appends the output spikes as `(t_us, neuron)` to `out` (the
    /// loop's form).
    fn run_to(&mut self, until_us: u64, out: &mut Vec<(u64, u8)>) {
        let mut ev = std::mem::take(&mut self.out_events);
        ev.clear();
        self.run_until(until_us, &mut ev);
        out.extend(ev.iter().map(|e| (e.t_us, e.neuron)));
        self.out_events = ev;
    }
}

impl crate::interface::SpikingChip for Chip {
    /// Queues `stimuli` (time µs, address) and runs to `until_us`; a stimulus the chip rejects
    /// (bad address, in the past) ends the run with its message.
    fn advance(
        &mut self,
        until_us: u64,
        stimuli: &[(u64, u32)],
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), crate::interface::ChipError> {
        self.push_events(stimuli)
            .map_err(|e| crate::interface::ChipError(e.to_string()))?;
        self.run_to(until_us, out);
        Ok(())
    }

    /// [`Self::advance`] with the stimuli as trains ([`Chip::push_trains`]).
    fn advance_trains(
        &mut self,
        until_us: u64,
        stimuli: &StimulusTrains,
        out: &mut Vec<(u64, u8)>,
    ) -> Result<(), crate::interface::ChipError> {
        self.push_trains(stimuli)
            .map_err(|e| crate::interface::ChipError(e.to_string()))?;
        self.run_to(until_us, out);
        Ok(())
    }

    fn set_learning(&mut self, enabled: bool) {
        Chip::set_learning(self, enabled);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Interleaved regular trains (µs periods that are and are not whole ticks), single
    /// inputs, bad addresses and inputs in the past, in the closed loop's form.
    fn events(
        trains: &[(u32, u64, u64, u16)],
        singles: &[(u64, u32)],
        offset: u64,
    ) -> Vec<(u64, u32)> {
        let mut v: Vec<(u64, u32)> = singles.iter().map(|&(t, a)| (t + offset, a)).collect();
        for &(addr, t0, p, n) in trains {
            v.extend((0..u64::from(n)).map(|k| (offset + t0 + k * p, addr)));
        }
        v.sort_by_key(|e| e.0);
        v
    }

    /// One train of a test slice: targets as (neuron, row), first µs, period µs, count.
    type TrainSpec = (Vec<(u32, u32)>, u64, u64, u32);

    /// A test slice in train form, offset by `offset` µs.
    fn trains_of(spec: &[TrainSpec], offset: u64) -> StimulusTrains {
        let mut s = StimulusTrains::new();
        for (targets, t0, p, c) in spec {
            let a: Vec<u32> = targets.iter().map(|&(n, row)| row * 256 + n).collect();
            s.push(offset + t0, *p, *c, &a);
        }
        s
    }

    /// Two chips after pushing the same inputs two ways: the same result, the same queues
    /// and the same wake-up entries.
    fn same_pushes(
        a: &Chip,
        b: &Chip,
        ra: &Result<(), EmuError>,
        rb: &Result<(), EmuError>,
    ) -> Result<(), proptest::test_runner::TestCaseError> {
        proptest::prop_assert_eq!(format!("{ra:?}"), format!("{rb:?}"));
        proptest::prop_assert_eq!(format!("{:?}", a.pending), format!("{:?}", b.pending));
        proptest::prop_assert_eq!(
            a.wake.clone().into_sorted_vec(),
            b.wake.clone().into_sorted_vec()
        );
        Ok(())
    }

    /// Chips `a` (trains) and `b` (expanded events) after the same slices: the same
    /// results, queues, wake-ups, output spikes and neuron states.
    fn trains_vs_events(
        spec: &[TrainSpec],
        batches: u64,
        late: bool,
        cfg: ChipConfig,
    ) -> Result<usize, proptest::test_runner::TestCaseError> {
        let mut a = Chip::new(1, cfg);
        let mut b = a.clone();
        let (mut oa, mut ob) = (Vec::new(), Vec::new());
        for k in 0..batches {
            let mut s = trains_of(spec, k * 5000);
            if late && k > 0 {
                // An input in the past: rejected, the slice goes the expanded way.
                s.push(3, 0, 1, &[512 * 256 + 1]);
            }
            let mut ev = Vec::new();
            s.expand(&mut ev);
            let ra = a.push_trains(&s);
            let rb = b.push_events(&ev);
            same_pushes(&a, &b, &ra, &rb)?;
            proptest::prop_assert!(a.train_multi.is_empty());
            proptest::prop_assert!(a.train_hits.iter().all(|&h| h == 0));
            a.run_until(k * 5000 + 4000, &mut oa);
            b.run_until(k * 5000 + 4000, &mut ob);
            proptest::prop_assert_eq!(&oa, &ob);
            proptest::prop_assert_eq!(format!("{:?}", a.state), format!("{:?}", b.state));
        }
        a.run_until(batches * 5000 + 20_000, &mut oa);
        b.run_until(batches * 5000 + 20_000, &mut ob);
        proptest::prop_assert_eq!(&oa, &ob);
        proptest::prop_assert_eq!(format!("{:?}", a.state), format!("{:?}", b.state));
        Ok(oa.len())
    }

    #[test]
    fn parked_neurons_run_as_in_the_plain_loop() {
        // The test network, a 5 kHz inhibitory train into neurons 10-29 from 100 ms on (floor
        // steps to the end of a run), and runs of 1-9 windows: parking on and off give the
        // same spikes and the same neuron states, bit for bit.
        let mut a = Chip::new(2, ChipConfig::default());
        for w in testnet::words() {
            a.apply(w).expect("valid testnet word");
        }
        let mut b = a.clone();
        b.no_park = true;
        let (mut oa, mut ob) = (Vec::new(), Vec::new());
        let (mut t, mut k) = (0u64, 0u64);
        while t < 400_000 {
            let next = t + 1_280 * (1 + k % 9) + 7 * (k % 3);
            let mut s = testnet::stimuli(t, next);
            for n in 10..30u32 {
                s.extend(regular_train(
                    519 * 256 + n,
                    5000.0,
                    0.0,
                    t.max(100_000),
                    next,
                ));
            }
            s.sort_by_key(|x| x.t_us);
            a.push_stimuli(s.iter().copied()).expect("valid stimuli");
            b.push_stimuli(s.iter().copied()).expect("valid stimuli");
            a.run_until(next, &mut oa);
            b.run_until(next, &mut ob);
            assert_eq!(oa, ob, "run to {next} µs");
            assert_eq!(format!("{:?}", a.state), format!("{:?}", b.state));
            assert_eq!(a.awake, b.awake);
            (t, k) = (next, k + 1);
        }
        assert!(oa.len() > 1000, "the network fires ({} spikes)", oa.len());
        assert!(a.parks > 1000, "neurons were parked ({})", a.parks);
        assert_eq!(b.parks, 0);
    }

    #[test]
    fn trains_drive_spikes_as_their_events_do() {
        // Excitatory 5 kHz into two neurons (one also with an overlapping 3 kHz train of
        // a period that is not whole ticks), inhibition into a third.
        let spec = vec![
            (vec![(0, 512), (1, 512)], 0, 200, 25),
            (vec![(1, 513)], 7, 333, 15),
            (vec![(2, 516), (0, 300)], 100, 200, 24),
        ];
        for cfg in [ChipConfig::default(), ChipConfig::reference()] {
            let spikes = trains_vs_events(&spec, 4, false, cfg).expect("identical");
            assert!(spikes > 0, "the case drives spikes");
        }
    }

    proptest::proptest! {
        /// `push_trains` gives what `push_events` on the expanded form gives: random trains
        /// into a few neurons (several targets, the same neuron twice, overlapping trains,
        /// µs periods that are and are not whole ticks, bad addresses, an input in the
        /// past), over several slices with runs in between.
        #[test]
        fn push_trains_is_push_events_of_the_expansion(
            spec in proptest::collection::vec(
                (
                    proptest::collection::vec(
                        (0u32..5, proptest::sample::select(vec![300u32, 301, 512, 513, 516, 519, 2])),
                        1..4,
                    ),
                    0u64..400,
                    proptest::sample::select(vec![10u64, 20, 200, 15, 7, 1000, 0, 333]),
                    1u32..40,
                ),
                0..7,
            ),
            bad in proptest::bool::weighted(0.1),
            batches in 1u64..4,
            late in proptest::bool::weighted(0.2),
        ) {
            let mut spec = spec;
            if bad && !spec.is_empty() {
                spec[0].0.push((1, 520));
            }
            trains_vs_events(&spec, batches, late, ChipConfig::default())?;
        }
    }

    proptest::proptest! {
        /// The merge of many pairs into few neurons (split trains as the interface's rounded
        /// periods give them, single spikes, the same neuron twice in one train, periods of
        /// 0 µs, more pairs into a neuron than the merge takes) gives the expanded order too.
        #[test]
        fn push_trains_merges_pairs_in_the_expanded_order(
            spec in proptest::collection::vec(
                (
                    proptest::collection::vec(
                        (0u32..2, proptest::sample::select(vec![300u32, 512, 516, 2])),
                        1..3,
                    ),
                    0u64..2000,
                    proptest::sample::select(vec![10u64, 200, 1250, 333, 7, 0]),
                    1u32..6,
                ),
                1..20,
            ),
            batches in 1u64..3,
        ) {
            trains_vs_events(&spec, batches, false, ChipConfig::default())?;
        }
    }

    proptest::proptest! {
        /// `push_events` (with its shortcut for the next input of a back train) leaves the
        /// queues, the wake-ups and the result of pushing the same inputs one by one.
        #[test]
        fn push_events_queues_what_single_pushes_queue(
            trains in proptest::collection::vec(
                (
                    (0u32..4, proptest::sample::select(vec![300u32, 301, 516, 519, 2, 520])),
                    0u64..400,
                    proptest::sample::select(vec![10u64, 20, 200, 15, 7, 1000]),
                    1u16..40,
                ),
                0..6,
            ),
            singles in proptest::collection::vec((0u64..3000, 0u32..44), 0..12),
            batches in 1u64..3,
            late in proptest::bool::ANY,
        ) {
            let trains: Vec<(u32, u64, u64, u16)> = trains
                .iter()
                .map(|&((n, row), t0, p, c)| (row * 256 + n, t0, p, c))
                .collect();
            let singles: Vec<(u64, u32)> = singles
                .iter()
                .map(|&(t, a)| (t, (a / 4 + 510) * 256 + a % 4))
                .collect();
            let mut a = Chip::new(1, ChipConfig::default());
            let mut b = a.clone();
            let mut out = Vec::new();
            for k in 0..batches {
                let mut ev = events(&trains, &singles, k * 5000);
                if late && k > 0 {
                    // An input in the past is rejected, the ones before it stay queued.
                    ev.insert(ev.len() / 2, (0, 5));
                }
                let ra = a.push_events(&ev);
                let mut rb = Ok(());
                for &(t_us, addr) in &ev {
                    rb = b.push_stimulus(Stimulus { t_us, addr });
                    if rb.is_err() {
                        break;
                    }
                }
                same_pushes(&a, &b, &ra, &rb)?;
                proptest::prop_assert!(a.push_armed.is_empty());
                // Run a little of the first batch, so the next one finds queues partly taken.
                a.run_until(k * 5000 + 1000, &mut out);
                b.run_until(k * 5000 + 1000, &mut out);
            }
        }
    }
}
