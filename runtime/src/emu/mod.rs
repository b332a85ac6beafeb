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

//! The files, one job each:
//! - this file: the [`Chip`] and its state, created from a seed;
//! - `config`: [`ChipConfig`] and the [`Integrator`] it selects;
//! - `error`: [`EmuError`], the emulator API's caller errors;
//! - `event`: the [`Stimulus`] and [`OutEvent`] events and [`regular_train`];
//! - `program`: the AER programming path (words, latches, leak selects, biases, learning);
//! - `readout`: state read-out, and the plastic array read back by spikes;
//! - `intake`: stimulus intake into the per-neuron queues (single, event slices, trains);
//! - `fanout`: the recurrent fan-out and per-neuron input flags, from the latches;
//! - `schedule`: the run loop (windows, sleep and wake-up, soma steps, spike delivery);
//! - `spiking`: the closed loop's [`SpikingChip`](crate::interface::SpikingChip) impl.

mod config;
mod error;
mod event;
mod fanout;
mod intake;
pub mod mismatch;
pub mod neuron;
mod pending;
pub mod plastic;
mod program;
mod readout;
mod schedule;
mod spiking;
#[cfg(any(test, feature = "test-support"))]
pub mod testnet;

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use snn_rolls::bias::BIAS_COUNT;
use snn_rolls::circuit::PhysicalParams;

pub use config::{ChipConfig, Integrator};
pub use error::EmuError;
pub use event::{OutEvent, Stimulus, regular_train};
use intake::PushFast;
use mismatch::ChipMismatch;
pub use mismatch::MismatchSpec;
pub use neuron::{DT, FastTol};
use neuron::{NeuronConsts, NeuronState};
use pending::Pending;
use plastic::PlasticArray;
pub use readout::READOUT_DC;
use schedule::Awake;

/// The bias id table, re-exported for users of [`Chip::set_bias`].
pub use snn_rolls::bias::id as bias_id;

/// Number of neurons.
pub const NEURONS: usize = snn_rolls::NEURONS;
/// One past the largest stimulus address (520 rows × 256 neurons).
pub const STIMULUS_END: u32 = snn_rolls::addr::STIMULUS_END;
/// Neurons per synapse row of the stimulus address space (`row * ROW_NEURONS + neuron`).
const ROW_NEURONS: u32 = NEURONS as u32;
/// Synapse row of the first non-plastic synapse (`NON_PLASTIC_ROW + pre`).
const NON_PLASTIC_ROW: u16 = snn_rolls::NON_PLASTIC_ROWS.start;
/// Synapse row of the first virtual synapse (four excitatory rows, then four inhibitory).
const VIRTUAL_ROW: u16 = snn_rolls::VIRTUAL_ROWS.start;
/// Synapse row of the first inhibitory virtual synapse.
const VIRTUAL_INH_ROW: u16 = snn_rolls::VIRTUAL_INH_ROWS.start;
/// Ticks per µs denominator: one tick is 10 µs.
const TICK_US: u64 = 10;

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

/// The neuron of stimulus address `addr`.
#[inline(always)]
fn addr_neuron(addr: u32) -> usize {
    (addr % ROW_NEURONS) as usize
}

/// The synapse row of stimulus address `addr` (below 520 for an address below
/// [`STIMULUS_END`]).
#[inline(always)]
fn addr_row(addr: u32) -> u16 {
    (addr / ROW_NEURONS) as u16
}

/// The stimulus address of synapse row `row` of neuron `neuron`.
#[inline(always)]
fn address(row: u32, neuron: u32) -> u32 {
    row * ROW_NEURONS + neuron
}

/// Index of the synapse `pre → post` in the `post * NEURONS + pre` arrays (latches, plastic
/// weights, synapse mismatch).
#[inline(always)]
fn synapse(pre: usize, post: usize) -> usize {
    post * NEURONS + pre
}

/// STP latch bits in [`Chip`]'s matrix (same indices as
/// [`StpLatch::index`](snn_rolls::StpLatch::index)).
mod stp_bit {
    pub const CONNECT: u8 = 1;
    pub const EXC: u8 = 2;
    pub const W0: u8 = 4;
    pub const W1: u8 = 8;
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
    /// STP latches, `post * NEURONS + pre`, bits as [`StpLatch::index`].
    stp: Vec<u8>,
    /// LTP latches, `post * NEURONS + pre`, bit 0 connect, bit 1 broadcast.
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
            stp: vec![0; snn_rolls::ARRAY_CELLS],
            ltp: vec![0; snn_rolls::ARRAY_CELLS],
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
}
