//! Predicted firing rates: what a target's neurons do under the program's drives.
//!
//! A back end that can predict rates implements [`RateModel`] (built from the program's
//! parameters, see [`crate::target::Target::rate_model`]); the compiler then
//! 1. picks the drive (virtual row and rate) of every `gate active` inverter so that it fires
//!    alone and is silenced while a gate neuron fires, or reports E1110 at the gate;
//! 2. warns where an external drive leaves its neurons predicted silent (W1040) or near the
//!    refractory limit (W1041), evaluating each drive on its own (a command value, a sensor
//!    bin, a neuron's tonic drive) together with the neuron's always-on tonic drives.
//!
//! Rates are those of a mismatch-free neuron driven by regular trains. A chip's neurons differ
//! by mismatch, so a drive counts as "fires" only if it still fires with its excitatory rates
//! scaled by `1 − `[`MISMATCH_MARGIN`], and "silent" only if it stays silent scaled by
//! `1 + `[`MISMATCH_MARGIN`] (docs/rates.md says how the margin was measured).

use std::collections::{BTreeMap, BTreeSet};

use crate::arena::Handle;

use snn_lang::codes;
use snn_lang::{Diagnostic, Span};

use crate::ir::{
    AuxKind, GateMode, InputId, InputSource, Network, NeuronId, Polarity, PopRole, Quantized,
    TauSelect,
};
use crate::validate::NetworkInfo;

/// One input of a neuron, as the rate model sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// A regular spike train on virtual row `row` (within its polarity group) at `rate_hz`.
    Virtual {
        /// Excitatory or inhibitory group.
        polarity: Polarity,
        /// Row within the group, `0..virtual_*_rows`.
        row: u8,
        /// Spike rate in Hz.
        rate_hz: f64,
    },
    /// A static synapse of signed quantised `level` from a neuron firing at `rate_hz`.
    Static {
        /// Signed level, `±1..=±levels`.
        level: i8,
        /// Pre-synaptic rate in Hz.
        rate_hz: f64,
    },
    /// A plastic synapse in state `high` (or low) from a neuron firing at `rate_hz`.
    Plastic {
        /// Potentiated state.
        high: bool,
        /// Pre-synaptic rate in Hz.
        rate_hz: f64,
    },
}

impl Drive {
    /// The same drive with its rate scaled by `k` if it excites (mismatch margins).
    fn scaled_exc(self, k: f64) -> Drive {
        match self {
            Drive::Virtual {
                polarity: Polarity::Exc,
                row,
                rate_hz,
            } => Drive::Virtual {
                polarity: Polarity::Exc,
                row,
                rate_hz: rate_hz * k,
            },
            Drive::Static { level, rate_hz } if level > 0 => Drive::Static {
                level,
                rate_hz: rate_hz * k,
            },
            Drive::Plastic { high, rate_hz } => Drive::Plastic {
                high,
                rate_hz: rate_hz * k,
            },
            d => d,
        }
    }
}

/// A target's prediction of steady firing rates (nominal neuron, regular input trains).
pub trait RateModel {
    /// Steady firing rate in Hz of a neuron on leak `tau` under `drives` (0 = silent).
    fn rate_hz(&self, tau: TauSelect, drives: &[Drive]) -> f64;
    /// The highest rate a neuron can fire at (1 / refractory period), in Hz.
    fn max_rate_hz(&self) -> f64;
}

/// Relative spread of a drive's effect across a chip's neurons that the predictions allow for
/// (measured on chips 1-20, docs/rates.md).
pub const MISMATCH_MARGIN: f64 = 0.34;
/// Below this rate (Hz) a neuron counts as not firing reliably.
pub const MIN_FIRING_HZ: f64 = 5.0;
/// Above this fraction of [`RateModel::max_rate_hz`] a neuron counts as saturated.
pub const SATURATION: f64 = 0.9;
/// Rate (Hz) assumed for a gate neuron that has no external drive to predict its rate from.
pub const GATE_ASSUMED_HZ: f64 = 50.0;
/// Candidate rates (Hz) of a gate inverter's tonic drive, tried on every row, weakest first.
pub const INVERTER_RATES_HZ: [f64; 16] = [
    50.0, 60.0, 70.0, 85.0, 100.0, 120.0, 150.0, 180.0, 220.0, 270.0, 330.0, 400.0, 500.0, 600.0,
    800.0, 1000.0,
];

/// Runs the rate checks: sets the drive of every gate inverter (in `net` and `info`) and
/// returns the warnings, or the E1110 errors.
pub fn apply(
    net: &mut Network,
    info: &mut NetworkInfo,
    q: &Quantized,
    model: &dyn RateModel,
    exc_rows: u8,
) -> Result<Vec<Diagnostic>, Vec<Diagnostic>> {
    let errs = inverters(net, info, q, model, exc_rows);
    if !errs.is_empty() {
        return Err(errs);
    }
    let mut w = warnings(net, info, model, exc_rows);
    w.extend(silent_gates(net, info, q, model));
    Ok(w)
}

/// Drive of one input route as the model sees it.
fn route_drive(net: &Network, info: &NetworkInfo, i: InputId) -> Drive {
    let r = &net.inputs[i];
    Drive::Virtual {
        polarity: r.polarity,
        row: info.input_rows.get(i.index()).copied().unwrap_or(0),
        rate_hz: r.rate_hz,
    }
}

fn tau_of(net: &Network, n: NeuronId) -> TauSelect {
    net.populations[net.neurons[n].pop].settings.tau
}

/// The neurons' always-on (tonic) drives.
fn tonic(net: &Network, info: &NetworkInfo) -> BTreeMap<NeuronId, Vec<Drive>> {
    let mut m: BTreeMap<NeuronId, Vec<Drive>> = BTreeMap::new();
    for (h, r) in net.inputs.iter() {
        if r.source == InputSource::Tonic {
            m.entry(r.target)
                .or_default()
                .push(route_drive(net, info, h));
        }
    }
    m
}

/// Predicted rate of a gate neuron: the weakest of its firing external drives, each with its
/// tonic drives; [`GATE_ASSUMED_HZ`] if none is predicted to fire.
fn gate_rate(
    net: &Network,
    info: &NetworkInfo,
    model: &dyn RateModel,
    tonic: &BTreeMap<NeuronId, Vec<Drive>>,
    g: NeuronId,
) -> f64 {
    let base = tonic.get(&g).cloned().unwrap_or_default();
    let tau = tau_of(net, g);
    let mut best: Option<f64> = None;
    let mut consider = |drives: &[Drive]| {
        let r = model.rate_hz(tau, &scaled(drives, 1.0 - MISMATCH_MARGIN));
        if r >= MIN_FIRING_HZ {
            best = Some(best.map_or(r, |b: f64| b.min(r)));
        }
    };
    if !base.is_empty() {
        consider(&base);
    }
    for (h, r) in net.inputs.iter() {
        if r.target == g && r.source != InputSource::Tonic && r.polarity == Polarity::Exc {
            let mut d = base.clone();
            d.push(route_drive(net, info, h));
            consider(&d);
        }
    }
    best.unwrap_or(GATE_ASSUMED_HZ)
}

fn scaled(drives: &[Drive], k: f64) -> Vec<Drive> {
    drives.iter().map(|d| d.scaled_exc(k)).collect()
}

/// Excitatory drives of neuron `n` taken one at a time, each with `n`'s tonic drives (just the
/// tonic drives if it has no other).
fn single_drives(
    net: &Network,
    info: &NetworkInfo,
    tonic: &BTreeMap<NeuronId, Vec<Drive>>,
    n: NeuronId,
) -> Vec<Vec<Drive>> {
    let base = tonic.get(&n).cloned().unwrap_or_default();
    let mut out: Vec<Vec<Drive>> = net
        .inputs
        .iter()
        .filter(|(_, r)| {
            r.target == n && r.source != InputSource::Tonic && r.polarity == Polarity::Exc
        })
        .map(|(h, _)| {
            let mut d = base.clone();
            d.push(route_drive(net, info, h));
            d
        })
        .collect();
    if out.is_empty() && !base.is_empty() {
        out.push(base);
    }
    out
}

/// The largest factor `k` in `lo..hi` (bisection) with `ok(k)`, assuming `ok` holds below it.
fn largest(lo: f64, hi: f64, ok: impl Fn(f64) -> bool) -> f64 {
    if !ok(lo) {
        return 0.0;
    }
    let (mut a, mut b) = (lo, hi);
    for _ in 0..24 {
        let m = (a + b) / 2.0;
        if ok(m) { a = m } else { b = m }
    }
    a
}

/// Step 1: the drive of every gate inverter. A candidate (row, rate) is scored by the relative
/// margin it leaves on each of three conditions: the inverter fires alone (its drive may drop
/// by the margin), the weakest gate neuron silences it (its drive may rise by the margin), and
/// at its weakest rate it silences every pre neuron under each of their drives. The best
/// candidate is taken if every margin reaches [`MISMATCH_MARGIN`].
fn inverters(
    net: &mut Network,
    info: &mut NetworkInfo,
    q: &Quantized,
    model: &dyn RateModel,
    exc_rows: u8,
) -> Vec<Diagnostic> {
    let tonic = tonic(net, info);
    let mut errs = Vec::new();
    let gates: Vec<_> = net
        .gates
        .iter()
        .filter(|(_, g)| g.mode == GateMode::WhenActive)
        .filter_map(|(_, g)| g.inverter.map(|inv| (inv, g.gate_neurons.clone(), g.span)))
        .collect();
    for (inv_pop, gate_neurons, span) in gates {
        let pop = &net.populations[inv_pop];
        if pop.role != PopRole::Auxiliary(AuxKind::GateInverter) || pop.is_empty() {
            continue;
        }
        let inv = pop.first;
        let tau = pop.settings.tau;
        let Some(route) = net
            .inputs
            .iter()
            .find(|(_, r)| r.target == inv && r.source == InputSource::Tonic)
            .map(|(h, _)| h)
        else {
            continue;
        };
        // Gate -> inverter and inverter -> pre synapses, with their quantised levels.
        let level = |pre: Option<NeuronId>, post: Option<NeuronId>| {
            net.synapses
                .iter()
                .find(|(_, s)| pre.is_none_or(|p| s.pre == p) && post.is_none_or(|p| s.post == p))
                .and_then(|(h, s)| q.levels.get(h.index()).map(|&l| (l, s.post)))
        };
        let Some((gate_level, _)) = level(None, Some(inv)) else {
            continue;
        };
        let pres: Vec<(NeuronId, i8)> = net
            .synapses
            .iter()
            .filter(|(_, s)| s.pre == inv)
            .filter_map(|(h, s)| q.levels.get(h.index()).map(|&l| (s.post, l)))
            .collect();
        let weakest = gate_neurons
            .iter()
            .map(|&g| gate_rate(net, info, model, &tonic, g))
            .fold(f64::INFINITY, f64::min);
        let weakest = if weakest.is_finite() {
            weakest
        } else {
            GATE_ASSUMED_HZ
        };
        let pre_drives: Vec<(TauSelect, Vec<Drive>)> = pres
            .iter()
            .flat_map(|&(n, _)| {
                let tau = tau_of(net, n);
                single_drives(net, info, &tonic, n)
                    .into_iter()
                    .map(move |d| (tau, d))
            })
            .collect();
        let out_level = pres.first().map_or(gate_level, |&(_, l)| l);
        let mut best: Option<(f64, u8, f64)> = None;
        let mut best_any = f64::NEG_INFINITY;
        for &rate_hz in &INVERTER_RATES_HZ {
            for row in 0..exc_rows {
                let drive = Drive::Virtual {
                    polarity: Polarity::Exc,
                    row,
                    rate_hz,
                };
                // 1. fires alone: how far may its drive drop?
                let lowest = 1.0
                    - largest(0.0, 1.0, |k| {
                        model.rate_hz(tau, &[drive.scaled_exc(1.0 - k)]) >= MIN_FIRING_HZ
                    });
                let fire = 1.0 - lowest;
                // 2. silenced by the weakest gate neuron: how far may its drive rise?
                let gate = Drive::Static {
                    level: gate_level,
                    rate_hz: weakest,
                };
                let silenced = largest(0.0, 4.0, |k| {
                    model.rate_hz(tau, &[drive.scaled_exc(1.0 + k), gate]) == 0.0
                });
                let silenced = if model.rate_hz(tau, &[drive, gate]) == 0.0 {
                    silenced
                } else {
                    -1.0
                };
                // 3. at its weakest, it silences every pre neuron under each drive.
                let inv_rate = model.rate_hz(tau, &[drive.scaled_exc(1.0 - MISMATCH_MARGIN)]);
                let release = pre_drives
                    .iter()
                    .map(|(t, d)| {
                        let inh = Drive::Static {
                            level: out_level,
                            rate_hz: inv_rate,
                        };
                        let ok = |k: f64| {
                            let mut v = scaled(d, 1.0 + k);
                            v.push(inh);
                            model.rate_hz(*t, &v) == 0.0
                        };
                        if ok(0.0) { largest(0.0, 4.0, ok) } else { -1.0 }
                    })
                    .fold(4.0, f64::min);
                let score = (fire.min(silenced).min(release)) / MISMATCH_MARGIN;
                best_any = best_any.max(score);
                if score >= 1.0 && best.is_none_or(|(s, _, _)| score > s) {
                    best = Some((score, row, rate_hz));
                }
            }
        }
        match best {
            Some((_, row, rate_hz)) => {
                net.inputs[route].rate_hz = rate_hz;
                net.inputs[route].row = Some(row);
                if let Some(r) = info.input_rows.get_mut(route.index()) {
                    *r = row;
                }
            }
            None => errs.push(
                Diagnostic::error(
                    codes::E1110,
                    "no drive lets the `gate active` inverter both obey its gate and hold \
                     its source silent",
                    span,
                    "gate here",
                )
                .with_note(format!(
                    "the inverter needs a tonic drive that makes it fire, that one gate neuron \
                     (predicted {weakest:.0} Hz) silences through level {gate_level}, and at \
                     which it silences the source through level {out_level}, each with a {:.0} % \
                     mismatch margin; no virtual row at {}-{} Hz does all three at these params",
                    MISMATCH_MARGIN * 100.0,
                    INVERTER_RATES_HZ[0],
                    INVERTER_RATES_HZ[INVERTER_RATES_HZ.len() - 1]
                ))
                .with_note(
                    "strengthen the gate weight (`gate active(P) -4`) or the level currents \
                     (`weight_unit` in `params`), drive the gate population harder, or drive \
                     the source more weakly",
                ),
            ),
        }
    }
    errs
}

/// Step 3: W1042 where a `gate silent(P)` gate is predicted not to silence its source: one
/// gate neuron at its weakest predicted rate, through the weakest of its inhibitory synapses
/// onto a source neuron, must hold that neuron silent under each of its drives on a nominal
/// chip (else the source keeps firing, and learning, while the gate population fires).
fn silent_gates(
    net: &Network,
    info: &NetworkInfo,
    q: &Quantized,
    model: &dyn RateModel,
) -> Vec<Diagnostic> {
    let tonic = tonic(net, info);
    let mut out = Vec::new();
    for (_, g) in net.gates.iter() {
        if g.mode != GateMode::WhenSilent || g.gate_neurons.is_empty() {
            continue;
        }
        let gates: BTreeSet<NeuronId> = g.gate_neurons.iter().copied().collect();
        let sources: BTreeSet<NeuronId> = net
            .synapses
            .iter()
            .filter(|(_, syn)| syn.projection == g.projection)
            .map(|(_, syn)| syn.pre)
            .collect();
        let weakest = g
            .gate_neurons
            .iter()
            .map(|&n| gate_rate(net, info, model, &tonic, n))
            .fold(f64::INFINITY, f64::min);
        let mut firing = 0usize;
        let mut worst = 0.0f64;
        for &src in &sources {
            let level = net
                .synapses
                .iter()
                .filter(|(_, syn)| syn.post == src && gates.contains(&syn.pre))
                .filter_map(|(h, _)| q.levels.get(h.index()).copied())
                .filter(|&l| l < 0)
                .max();
            let Some(level) = level else { continue };
            let inh = Drive::Static {
                level,
                rate_hz: weakest,
            };
            let tau = tau_of(net, src);
            let kept = single_drives(net, info, &tonic, src)
                .into_iter()
                .map(|mut d| {
                    d.push(inh);
                    model.rate_hz(tau, &d)
                })
                .fold(0.0, f64::max);
            if kept > 0.0 {
                firing += 1;
                worst = worst.max(kept);
            }
        }
        if firing == 0 {
            continue;
        }
        let first = sources.first().map(|&n| net.neurons[n].pop);
        let src_name = first.map_or("", |p| net.populations[p].name.as_str());
        out.push(
            Diagnostic::warning(
                codes::W1042,
                format!(
                    "`gate silent` is predicted not to silence `{src_name}`: {firing} of its {} \
                     neurons keep firing, and learning, while a gate neuron fires",
                    sources.len()
                ),
                g.span,
                format!("up to {worst:.0} Hz with one gate neuron at {weakest:.0} Hz"),
            )
            .with_note(
                "use a stronger gate weight (down to the strongest inhibitory level) or larger \
                 level currents (`weight_unit` in `params`), or drive the source more weakly",
            ),
        );
    }
    out
}

/// One external drive: the routes that are on together.
struct DriveGroup {
    /// Where the warning points (the tonic setting, sensor or command).
    span: Span,
    /// How the source is named in the message.
    what: String,
    /// Its routes.
    routes: Vec<InputId>,
}

/// The drives to evaluate one at a time: each tonic setting, each sensor bin, each command
/// value (a switch: the whole command).
fn drive_groups(net: &Network) -> Vec<DriveGroup> {
    let mut groups: BTreeMap<(Span, u8, Option<u32>), DriveGroup> = BTreeMap::new();
    for (h, r) in net.inputs.iter() {
        let (kind, value, what) = match r.source {
            InputSource::Tonic => (0, None, "tonic drive".to_string()),
            InputSource::SensorBin { sensor, bin } => (
                1,
                Some(bin),
                format!("sensor `{}`", net.sensors[sensor].name),
            ),
            InputSource::Command { command, value } => (
                2,
                value,
                format!("command `{}`", net.commands[command].name),
            ),
        };
        groups
            .entry((r.span, kind, value))
            .or_insert_with(|| DriveGroup {
                span: r.span,
                what,
                routes: Vec::new(),
            })
            .routes
            .push(h);
    }
    groups.into_values().collect()
}

/// What one drive does to the neurons it excites.
#[derive(Default)]
struct Tally {
    /// Neurons excited.
    neurons: usize,
    /// Predicted silent on a nominal chip.
    silent: usize,
    /// Firing on a nominal chip, silent within the mismatch margin.
    weak: usize,
    /// At or above [`SATURATION`] of the limit.
    saturated: usize,
    /// Lowest and highest nominal rate.
    low: f64,
    high: f64,
    /// Values (sensor bins, command values) evaluated, and those with a silent neuron.
    values: usize,
    silent_values: usize,
    /// One excitatory drive (row, rate) for the help line.
    example: Option<(u8, f64)>,
}

/// Step 2: W1040 / W1041, one per drive source (each value evaluated on its own), at its span.
fn warnings(
    net: &Network,
    info: &NetworkInfo,
    model: &dyn RateModel,
    exc_rows: u8,
) -> Vec<Diagnostic> {
    let tonic = tonic(net, info);
    let max = model.max_rate_hz();
    let mut per: BTreeMap<Span, (String, Tally)> = BTreeMap::new();
    for g in drive_groups(net) {
        // Targets this drive excites (a purely inhibitory drive is meant to silence).
        let mut targets: BTreeMap<NeuronId, Vec<Drive>> = BTreeMap::new();
        for &h in &g.routes {
            let r = &net.inputs[h];
            if r.polarity == Polarity::Exc {
                targets.entry(r.target).or_default();
            }
        }
        if targets.is_empty() {
            continue;
        }
        for &h in &g.routes {
            let r = &net.inputs[h];
            if let Some(d) = targets.get_mut(&r.target)
                && r.source != InputSource::Tonic
            {
                d.push(route_drive(net, info, h));
            }
        }
        let (_, t) = per.entry(g.span).or_insert_with(|| {
            (
                g.what.clone(),
                Tally {
                    low: f64::INFINITY,
                    ..Tally::default()
                },
            )
        });
        t.values += 1;
        let before = t.silent + t.weak;
        for (&n, extra) in &targets {
            let mut drives = tonic.get(&n).cloned().unwrap_or_default();
            drives.extend(extra.iter().copied());
            let tau = tau_of(net, n);
            let nominal = model.rate_hz(tau, &drives);
            let weakest = model.rate_hz(tau, &scaled(&drives, 1.0 - MISMATCH_MARGIN));
            t.neurons += 1;
            t.low = t.low.min(nominal);
            t.high = t.high.max(nominal);
            if nominal < MIN_FIRING_HZ {
                t.silent += 1;
            } else if weakest < MIN_FIRING_HZ {
                t.weak += 1;
            }
            if nominal >= SATURATION * max {
                t.saturated += 1;
            }
            if t.example.is_none()
                && let Some(&Drive::Virtual { row, rate_hz, .. }) = drives.iter().find(|d| {
                    matches!(
                        d,
                        Drive::Virtual {
                            polarity: Polarity::Exc,
                            ..
                        }
                    )
                })
            {
                t.example = Some((row, rate_hz));
            }
        }
        if t.silent + t.weak > before {
            t.silent_values += 1;
        }
    }
    let mut out = Vec::new();
    for (span, (what, t)) in per {
        let of = |k: usize| {
            if t.neurons == 1 {
                "its neuron".to_string()
            } else if k == t.neurons {
                format!("all {} of its neurons", t.neurons)
            } else {
                format!("{k} of its {} neurons", t.neurons)
            }
        };
        let each = if t.values > 1 {
            format!(
                " ({} of its {} values, each on its own)",
                t.silent_values, t.values
            )
        } else {
            String::new()
        };
        if t.silent + t.weak > 0 {
            let (row, rate) = t.example.unwrap_or((0, 0.0));
            let message = if t.silent > 0 {
                format!(
                    "the {what} leaves {} predicted silent{each}",
                    of(t.silent + t.weak)
                )
            } else {
                format!(
                    "the {what} drives {} too close to threshold to fire on every chip{each}",
                    of(t.weak)
                )
            };
            let mut d = Diagnostic::warning(
                codes::W1040,
                message,
                span,
                format!("predicted {:.0} Hz on a nominal chip", t.low),
            );
            if t.weak > 0 {
                d = d.with_note(format!(
                    "{} fire on a nominal chip, but less than {:.0} % above threshold: \
                     mismatch leaves some neurons of a real chip silent",
                    if t.weak == 1 {
                        "1 neuron would".to_string()
                    } else {
                        format!("{} neurons would", t.weak)
                    },
                    MISMATCH_MARGIN * 100.0 / (1.0 - MISMATCH_MARGIN)
                ));
            }
            out.push(d.with_note(suggest(model, row, rate, max, exc_rows)));
        } else if t.saturated > 0 {
            out.push(
                Diagnostic::warning(
                    codes::W1041,
                    format!(
                        "the {what} drives {} near the refractory limit{each}",
                        of(t.saturated)
                    ),
                    span,
                    format!("predicted {:.0} Hz, the limit is {max:.0} Hz", t.high),
                )
                .with_note(
                    "a saturated neuron no longer encodes its input; lower the rate or use a \
                     weaker row (row 0 has 1/8 of row 3's weight)",
                ),
            );
        }
    }
    out
}

/// "row K at R Hz gives about N Hz": the weakest row at the drive's rate that fires reliably.
fn suggest(model: &dyn RateModel, row: u8, rate: f64, max: f64, rows: u8) -> String {
    for k in row..rows {
        let d = [Drive::Virtual {
            polarity: Polarity::Exc,
            row: k,
            rate_hz: rate,
        }];
        let weakest = model.rate_hz(TauSelect::Default, &scaled(&d, 1.0 - MISMATCH_MARGIN));
        let nominal = model.rate_hz(TauSelect::Default, &d);
        if weakest >= MIN_FIRING_HZ && nominal < SATURATION * max {
            return format!("row {k} at {rate:.0} Hz gives about {nominal:.0} Hz");
        }
    }
    format!("raise the rate or use a stronger row (row {row} at {rate:.0} Hz is too weak)")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quant::quantise;
    use crate::target::test_spec;
    use crate::validate::validate;

    /// A threshold-linear neuron: input = Σ row gain · rate (virtual) + level · rate (static),
    /// rate = input − 100 above 100, capped at 500 Hz.
    struct Linear;

    impl RateModel for Linear {
        fn rate_hz(&self, _tau: TauSelect, drives: &[Drive]) -> f64 {
            let gain = [0.125, 0.25, 0.5, 1.0];
            let input: f64 = drives
                .iter()
                .map(|d| match *d {
                    Drive::Virtual {
                        polarity,
                        row,
                        rate_hz,
                    } => {
                        let s = if polarity == Polarity::Exc { 1.0 } else { -1.0 };
                        s * gain[usize::from(row)] * rate_hz
                    }
                    Drive::Static { level, rate_hz } => f64::from(level) * rate_hz,
                    Drive::Plastic { high, rate_hz } => f64::from(u8::from(high)) * rate_hz,
                })
                .sum();
            (input - 100.0).clamp(0.0, 500.0)
        }

        fn max_rate_hz(&self) -> f64 {
            500.0
        }
    }

    fn run(
        src: &str,
    ) -> (
        Network,
        NetworkInfo,
        Result<Vec<Diagnostic>, Vec<Diagnostic>>,
    ) {
        let file = snn_lang::parse(src).expect("parses");
        let mut net = crate::lower::lower(&file).expect("lowers");
        let spec = test_spec(256);
        let mut info = validate(&net, &spec).expect("valid");
        let q = quantise(&net, &info, &spec).expect("quantises");
        let r = apply(&mut net, &mut info, &q, &Linear, 4);
        (net, info, r)
    }

    #[test]
    fn the_inverter_gets_a_drive_that_meets_every_margin() {
        let src = "pop cue[1];\npop t[1];\npop out[1];\n\
                   command t_on: excite t at 400 Hz row 3;\n\
                   command cue_on: excite cue at 150 Hz row 3;\n\
                   plastic cue -> out all gate active(t) -4;\n";
        let (net, info, r) = run(src);
        assert!(r.is_ok(), "{r:?}");
        let (h, route) = net
            .inputs
            .iter()
            .find(|(_, r)| r.source == InputSource::Tonic)
            .expect("the inverter's drive");
        let drive = Drive::Virtual {
            polarity: Polarity::Exc,
            row: info.input_rows[h.index()],
            rate_hz: route.rate_hz,
        };
        assert_eq!(route.row, Some(info.input_rows[h.index()]));
        let m = Linear;
        let tau = TauSelect::Default;
        assert!(m.rate_hz(tau, &[drive.scaled_exc(1.0 - MISMATCH_MARGIN)]) >= MIN_FIRING_HZ);
        // `t` at its weakest: 400 Hz on row 3 scaled by the margin.
        let t = m.rate_hz(
            tau,
            &[Drive::Virtual {
                polarity: Polarity::Exc,
                row: 3,
                rate_hz: 400.0 * (1.0 - MISMATCH_MARGIN),
            }],
        );
        let gate = Drive::Static {
            level: -4,
            rate_hz: t,
        };
        assert_eq!(
            m.rate_hz(tau, &[drive.scaled_exc(1.0 + MISMATCH_MARGIN), gate]),
            0.0
        );
    }

    #[test]
    fn a_gate_too_weak_for_any_drive_is_e1110_at_the_gate() {
        let src = "pop cue[1];\npop t[1];\npop out[1];\n\
                   command t_on: excite t at 150 Hz row 3;\n\
                   plastic cue -> out all gate active(t) -1;\n";
        let (_, _, r) = run(src);
        let errs = r.expect_err("E1110");
        assert_eq!(errs.len(), 1);
        assert_eq!(errs[0].code, codes::E1110.id);
        let at = src.find("gate active").expect("gate") as u32;
        assert_eq!(errs[0].primary.span.start, at);
    }

    #[test]
    fn warnings_come_one_per_drive_and_never_for_pure_inhibition() {
        let src = "pop a[3];\npop b[2] {\n    tonic 400 Hz row 3;\n}\npop c[2] {\n    tonic 300 Hz;\n}\n\
                   command weak[3]: excite a at 500 Hz;\n\
                   command hush[2]: inhibit b at 400 Hz row 3;\n\
                   command hot: excite b at 600 Hz row 2;\n";
        let (_, _, r) = run(src);
        let w = r.expect("no errors");
        let codes: Vec<&str> = w.iter().map(|d| d.code).collect();
        // `weak` (62.5 Hz of input), the tonic 300 Hz on row 0 (37.5 Hz): silent; `hot`:
        // 400 Hz on row 3 and 600 Hz on row 2 saturate. `hush` only inhibits.
        assert_eq!(
            codes,
            vec![codes::W1040.id, codes::W1040.id, codes::W1041.id],
            "{w:?}"
        );
        assert!(
            w[1].message.contains("3 of its 3 values"),
            "{}",
            w[1].message
        );
        assert!(w.iter().all(|d| !d.message.contains("hush")), "{w:?}");
    }
}
