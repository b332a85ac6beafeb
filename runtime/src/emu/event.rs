//! The chip's input and output events.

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
