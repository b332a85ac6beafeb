//! The learned state of a run: every plastic synapse of the image with its initial state (the
//! image's `LTP_HIGH` latch) and its final one (the emulated chip's digital read-out at the end
//! of the run), written as `weights.csv` and counted in `summary.json`'s `"plastic"`.
//!
//! The list has one entry per plastic synapse of the image (at most 65 536), whatever the run's
//! length, so it keeps a run's memory bounded.

use std::fmt::Write as _;
use std::path::Path;

use snn_rolls::{ChipImage, LTP_CONNECT};

use crate::emu::Chip;
use crate::metrics::PlasticCounts;

/// One plastic synapse, pre → post (physical neurons), with its state before and after a run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlasticSynapse {
    /// Physical pre-synaptic neuron (the synapse's row of the plastic array).
    pub pre: u8,
    /// `population[index]` of the pre neuron; empty when no population is placed there, or
    /// when the synapse has no connect latch (its row is not a neuron's output).
    pub pre_name: String,
    /// Physical post-synaptic neuron.
    pub post: u8,
    /// `population[index]` of the post neuron (empty if none).
    pub post_name: String,
    /// High (potentiated) when the run started.
    pub initial: bool,
    /// High when the run ended.
    pub last: bool,
}

/// The plastic synapses of a run, sorted by (pre, post).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LearnedState {
    /// One entry per plastic synapse of the image.
    pub synapses: Vec<PlasticSynapse>,
}

const HEADER: &str = "pre,pre_neuron,post,post_neuron,initial,final\n";

fn state(high: bool) -> &'static str {
    if high { "high" } else { "low" }
}

/// A CSV field: a 2-D index (`d[1,2]`) holds the separator, so it is quoted (RFC 4180).
fn field(name: &str) -> String {
    if name.contains(',') {
        format!("\"{name}\"")
    } else {
        name.to_string()
    }
}

impl LearnedState {
    /// The image's plastic synapses, each with its initial state as its final one (a run that
    /// has not started).
    pub fn initial(image: &ChipImage) -> LearnedState {
        let rev = image.reverse_map();
        let name = |n: u8| image.logical_name(&rev, n).unwrap_or_default();
        let mut synapses: Vec<PlasticSynapse> = image
            .plastic_synapses()
            .map(|(post, pre, high)| PlasticSynapse {
                pre,
                pre_name: if image.ltp.get(post, pre) & LTP_CONNECT != 0 {
                    name(pre)
                } else {
                    String::new()
                },
                post,
                post_name: name(post),
                initial: high,
                last: high,
            })
            .collect();
        synapses.sort_by_key(|s| (s.pre, s.post));
        LearnedState { synapses }
    }

    /// The image's plastic synapses with their final states read from `chip` (programmed with
    /// `image`, after the run).
    pub fn read(image: &ChipImage, chip: &Chip) -> LearnedState {
        let mut s = LearnedState::initial(image);
        for syn in &mut s.synapses {
            syn.last = chip.plastic_state(syn.pre, syn.post);
        }
        s
    }

    /// How many synapses end high and low, and how many changed state.
    pub fn counts(&self) -> PlasticCounts {
        let high = self.synapses.iter().filter(|s| s.last).count();
        PlasticCounts {
            high,
            low: self.synapses.len() - high,
            changed: self.synapses.iter().filter(|s| s.initial != s.last).count(),
        }
    }

    /// The `weights.csv` text: `pre,pre_neuron,post,post_neuron,initial,final`, one row per
    /// plastic synapse (states `high` or `low`), sorted by pre then post neuron.
    pub fn csv(&self) -> String {
        let mut s = String::with_capacity(HEADER.len() + 40 * self.synapses.len());
        s.push_str(HEADER);
        for syn in &self.synapses {
            // Writing into a String cannot fail.
            let _ = writeln!(
                s,
                "{},{},{},{},{},{}",
                field(&syn.pre_name),
                syn.pre,
                field(&syn.post_name),
                syn.post,
                state(syn.initial),
                state(syn.last)
            );
        }
        s
    }

    /// Writes `weights.csv` into `dir` atomically.
    pub fn write(&self, dir: &Path) -> std::io::Result<()> {
        crate::output::write_in(dir, "weights.csv", self.csv().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use snn_rolls::{LTP_HIGH, PopShape, PopulationMap};

    #[test]
    fn rows_name_both_ends_and_the_counts_follow_the_states() {
        let mut img = ChipImage::new();
        for (name, shape, phys) in [
            ("cue", PopShape::D1(2), vec![3u8, 4]),
            ("d", PopShape::D2(1, 2), vec![9, 10]),
        ] {
            for &n in &phys {
                img.neurons[usize::from(n)].used = true;
            }
            img.meta.populations.push(PopulationMap {
                name: name.into(),
                shape,
                phys,
                auxiliary: false,
            });
        }
        img.ltp.set(10, 4, LTP_CONNECT | LTP_HIGH);
        img.ltp.set(9, 3, LTP_CONNECT);
        img.ltp.set(9, 4, LTP_CONNECT);
        let mut s = LearnedState::initial(&img);
        assert_eq!(
            s.counts(),
            PlasticCounts {
                high: 1,
                low: 2,
                changed: 0
            }
        );
        s.synapses[0].last = true;
        assert_eq!(
            s.csv(),
            "pre,pre_neuron,post,post_neuron,initial,final\n\
             cue[0],3,\"d[0,0]\",9,low,high\n\
             cue[1],4,\"d[0,0]\",9,low,low\n\
             cue[1],4,\"d[0,1]\",10,high,high\n"
        );
        assert_eq!(
            s.counts(),
            PlasticCounts {
                high: 2,
                low: 1,
                changed: 1
            }
        );
    }
}
