//! Spike counts of an open-loop run (no plant, so no steps or holds): per population over the
//! whole run and inside each probe window, kept in a bounded state as the run goes.

use serde::{Deserialize, Serialize};

use crate::trace::{ProbeWindow, Trace};

/// One population's spikes over a window.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PopulationSpikes {
    /// Population name.
    pub name: String,
    /// Its neurons.
    pub neurons: usize,
    /// Output spikes of its neurons in the window.
    pub spikes: u64,
    /// Mean rate per neuron, Hz: `spikes / (neurons × window length)` (0 for an empty window).
    pub rate_hz: f64,
}

/// One probe window of an open-loop run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpenProbe {
    /// The probe's name.
    pub name: String,
    /// Start, s.
    pub start_s: f64,
    /// Length, s (cut at the run's end if it was interrupted).
    pub length_s: f64,
    /// Per population, in the image's order.
    pub populations: Vec<PopulationSpikes>,
}

/// The `"open_loop"` object of an open-loop run's `summary.json`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OpenLoopSummary {
    /// Per population over the whole run, in the image's order.
    pub populations: Vec<PopulationSpikes>,
    /// Per probe window, in schedule order.
    pub probes: Vec<OpenProbe>,
}

/// The counts behind [`OpenLoopSummary`], fed spikes and probe windows in time order.
#[derive(Clone, Debug)]
pub struct OpenStats {
    names: Vec<String>,
    sizes: Vec<usize>,
    /// Population of each physical neuron (its first, as `spikes.csv` labels it).
    pop_of: Vec<Option<usize>>,
    total: Vec<u64>,
    probes: Vec<(ProbeWindow, Vec<u64>)>,
    /// Probes whose window may still take spikes.
    active: Vec<usize>,
    duration_us: u64,
}

impl OpenStats {
    /// Counts for the populations `pops` (name, physical neurons).
    pub fn new(pops: &[(String, Vec<u8>)]) -> OpenStats {
        let mut s = OpenStats {
            names: Vec::new(),
            sizes: Vec::new(),
            pop_of: vec![None; snn_rolls::NEURONS],
            total: Vec::new(),
            probes: Vec::new(),
            active: Vec::new(),
            duration_us: 0,
        };
        for (name, neurons) in pops {
            let p = s.names.len();
            s.names.push(name.clone());
            s.sizes.push(neurons.len());
            s.total.push(0);
            for &n in neurons.iter() {
                s.pop_of[usize::from(n)].get_or_insert(p);
            }
        }
        s
    }

    /// A probe window, given before any spike inside it.
    pub fn probe(&mut self, p: &ProbeWindow) {
        self.active.push(self.probes.len());
        self.probes.push((p.clone(), vec![0; self.names.len()]));
    }

    /// Output spikes, in time order.
    pub fn spikes(&mut self, spikes: &[(u64, u8)]) {
        for &(t, n) in spikes {
            let Some(p) = self.pop_of[usize::from(n)] else {
                continue;
            };
            self.total[p] += 1;
            for &i in &self.active {
                let (w, counts) = &mut self.probes[i];
                if t >= w.start_us && t < w.start_us + w.length_us {
                    counts[p] += 1;
                }
            }
        }
    }

    /// Simulated time covered so far; windows that ended are no longer searched.
    pub fn reached(&mut self, t_us: u64) {
        self.duration_us = t_us;
        let probes = &self.probes;
        self.active
            .retain(|&i| probes[i].0.start_us + probes[i].0.length_us > t_us);
    }

    fn rows(&self, counts: &[u64], length_us: u64) -> Vec<PopulationSpikes> {
        self.names
            .iter()
            .zip(&self.sizes)
            .zip(counts)
            .map(|((name, &neurons), &spikes)| PopulationSpikes {
                name: name.clone(),
                neurons,
                spikes,
                rate_hz: if neurons == 0 || length_us == 0 {
                    0.0
                } else {
                    spikes as f64 / (neurons as f64 * length_us as f64 * 1e-6)
                },
            })
            .collect()
    }

    /// The summary object.
    pub fn finish(&self) -> OpenLoopSummary {
        let end = self.duration_us;
        OpenLoopSummary {
            populations: self.rows(&self.total, end),
            probes: self
                .probes
                .iter()
                .map(|(w, counts)| {
                    let length_us = (w.start_us + w.length_us)
                        .min(end)
                        .saturating_sub(w.start_us);
                    OpenProbe {
                        name: w.name.clone(),
                        start_s: w.start_us as f64 * 1e-6,
                        length_s: length_us as f64 * 1e-6,
                        populations: self.rows(counts, length_us),
                    }
                })
                .collect(),
        }
    }

    /// The summary object of a whole recorded trace.
    pub fn of_trace(trace: &Trace, pops: &[(String, Vec<u8>)]) -> OpenLoopSummary {
        let mut s = OpenStats::new(pops);
        for p in &trace.probes {
            s.probe(p);
        }
        s.spikes(&trace.spikes);
        s.reached(trace.duration_us);
        s.finish()
    }
}
