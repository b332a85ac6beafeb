//! Validation of a [`Network`] against a [`Target`]: every error at once, each located at the
//! construct at fault, and on success the [`NetworkInfo`] facts later stages rely on (after
//! naga `valid::ModuleInfo`: nothing places or quantises an unvalidated network).
//!
//! Steps, in order (each collects all its errors before the next runs):
//! 1. structure: handles in range, neuron numbering (IR invariants 1–3) — only a hand-built
//!    network can break these, lowering never does;
//! 2. size: total neurons against the target, naming every population and its count;
//! 3. pins: in range, matching the population size, not overlapping;
//! 4. settings: per-neuron tau select only where the target has it;
//! 5. synapses: weight levels within the target's levels, plastic synapses only on a target
//!    with a plastic array and only excitatory there if the array is excitatory-only, a
//!    (pre, post) pair of one array connected at most once (identical repeats are merged);
//! 6. fan-in per array against `max_fan_in`;
//! 7. input routes: finite positive rates, at most `virtual_exc_rows` / `virtual_inh_rows`
//!    distinct streams per neuron, requested rows in range and not claimed by two streams;
//!    each stream is given its virtual row here.

use std::collections::BTreeMap;

use snn_lang::codes;
use snn_lang::{Diagnostic, Span};

use crate::arena::Handle;
use crate::ir::{
    ArrayKind, InputId, Network, NeuronId, Polarity, PopId, SynapseId, TauSelect, Weight,
};
use crate::target::Target;

/// Facts about a valid network that placement, quantisation and the back ends use.
#[derive(Clone, Debug, PartialEq)]
pub struct NetworkInfo {
    /// Number of logical neurons (`0..neurons` are the valid `NeuronId`s).
    pub neurons: u32,
    /// Virtual row (within its polarity group, `0..virtual_*_rows`) of every input route,
    /// indexed by `InputId`. Routes of the same stream onto the same neuron share a row; a
    /// route's requested `row` is honoured, the other streams get the lowest free rows.
    pub input_rows: Vec<u8>,
    /// Distinct pre-synaptic neurons per post neuron on the static array, by `NeuronId`.
    pub fan_in_static: Vec<u32>,
    /// Distinct pre-synaptic neurons per post neuron on the plastic array, by `NeuronId`.
    pub fan_in_plastic: Vec<u32>,
    /// Synapses repeating an earlier identical one (same array, pair and weight), ascending;
    /// a back end programs each pair once.
    pub duplicates: Vec<SynapseId>,
    /// Synapse counts per array (duplicates not counted).
    pub counts: SynapseCounts,
}

/// Synapse counts of a network.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SynapseCounts {
    /// Excitatory synapses on the static array.
    pub static_exc: u32,
    /// Inhibitory synapses on the static array.
    pub static_inh: u32,
    /// Synapses on the plastic array.
    pub plastic: u32,
}

/// `pop[i]` or `pop[r,c]`: how messages name a logical neuron.
pub fn neuron_name(net: &Network, n: NeuronId) -> String {
    let Some(neuron) = net.neurons.get(n) else {
        return n.to_string();
    };
    let Some(pop) = net.populations.get(neuron.pop) else {
        return n.to_string();
    };
    match pop.shape {
        crate::ir::Shape::D2(_, cols) if cols > 0 => {
            format!(
                "{}[{},{}]",
                pop.name,
                neuron.index / cols,
                neuron.index % cols
            )
        }
        _ => format!("{}[{}]", pop.name, neuron.index),
    }
}

/// How messages name an input source: `tonic`, `imu bin 2`, `goal_cmd = 3`, `freeze`.
pub fn source_name(net: &Network, src: &crate::ir::InputSource) -> String {
    use crate::ir::InputSource;
    match *src {
        InputSource::Tonic => "tonic".into(),
        InputSource::SensorBin { sensor, bin } => net
            .sensors
            .get(sensor)
            .map_or_else(|| src.to_string(), |s| format!("{} bin {bin}", s.name)),
        InputSource::Command { command, value } => {
            let name = net
                .commands
                .get(command)
                .map_or_else(|| command.to_string(), |c| c.name.clone());
            match value {
                Some(v) => format!("{name} = {v}"),
                None => name,
            }
        }
    }
}

/// Validates `net` against `target`; returns every error found, or the network's facts.
pub fn validate(net: &Network, target: &dyn Target) -> Result<NetworkInfo, Vec<Diagnostic>> {
    let mut errs = Vec::new();
    check_structure(net, &mut errs);
    if !errs.is_empty() {
        // Later checks index arenas through these handles; stop before they could misbehave.
        return Err(errs);
    }
    check_size(net, target, &mut errs);
    check_pins(net, target, &mut errs);
    check_settings(net, target, &mut errs);
    let (duplicates, counts) = check_synapses(net, target, &mut errs);
    let (fan_in_static, fan_in_plastic) = check_fan_in(net, target, &duplicates, &mut errs);
    let input_rows = check_inputs(net, target, &mut errs);
    if errs.is_empty() {
        Ok(NetworkInfo {
            neurons: net.neurons.len() as u32,
            input_rows,
            fan_in_static,
            fan_in_plastic,
            duplicates,
            counts,
        })
    } else {
        Err(errs)
    }
}

fn check_structure(net: &Network, errs: &mut Vec<Diagnostic>) {
    let mut next = 0usize;
    for (p, pop) in net.populations.iter() {
        if pop.first.index() != next {
            errs.push(Diagnostic::error(
                codes::E1000,
                format!(
                    "internal: population `{}` ({p}) does not start at n{next}",
                    pop.name
                ),
                pop.span,
                "neuron numbering broken here",
            ));
        }
        for (i, n) in pop.neurons().enumerate() {
            match net.neurons.get(n) {
                Some(neu) if neu.pop == p && neu.index as usize == i => {}
                _ => errs.push(Diagnostic::error(
                    codes::E1000,
                    format!("internal: {n} is not neuron {i} of `{}`", pop.name),
                    pop.span,
                    "neuron numbering broken here",
                )),
            }
        }
        next = pop.first.index() + pop.len() as usize;
    }
    if next != net.neurons.len() {
        errs.push(Diagnostic::error(
            codes::E1000,
            format!(
                "internal: populations cover {next} neurons but the network has {}",
                net.neurons.len()
            ),
            Span::default(),
            "here",
        ));
    }
    let nn = net.neurons.len();
    for (s, syn) in net.synapses.iter() {
        let bad_proj = net.projections.get(syn.projection).is_none();
        if syn.pre.index() >= nn || syn.post.index() >= nn || bad_proj {
            errs.push(Diagnostic::error(
                codes::E1000,
                format!("internal: {s} refers to a missing neuron or projection"),
                Span::default(),
                "here",
            ));
        }
    }
    for (i, r) in net.inputs.iter() {
        if r.target.index() >= nn {
            errs.push(Diagnostic::error(
                codes::E1000,
                format!("internal: {i} targets a missing neuron"),
                r.span,
                "here",
            ));
        }
    }
    for (_, o) in net.outputs.iter() {
        if o.neurons.iter().any(|n| n.index() >= nn) {
            errs.push(Diagnostic::error(
                codes::E1000,
                format!("internal: output `{}` counts a missing neuron", o.name),
                o.span,
                "here",
            ));
        }
    }
}

fn check_size(net: &Network, target: &dyn Target, errs: &mut Vec<Diagnostic>) {
    let spec = target.spec();
    let total = net.neurons.len() as u64;
    if total <= u64::from(spec.neurons) {
        return;
    }
    // Primary label on the largest population: the most promising one to shrink.
    let Some((_, largest)) = net
        .populations
        .iter()
        .max_by_key(|(p, pop)| (pop.len(), std::cmp::Reverse(*p)))
    else {
        return;
    };
    let mut d = Diagnostic::error(
        codes::E1001,
        format!(
            "the network needs {total} neurons but {} has {}",
            spec.name, spec.neurons
        ),
        largest.span,
        format!("`{}`: {} neurons (largest)", largest.name, largest.len()),
    );
    // Name at most the SIZE_NAMED largest populations (in file order): a label per population
    // of a file with thousands of them would bury the message and take seconds to render.
    let mut named: Vec<PopId> = net.populations.iter().map(|(h, _)| h).collect();
    let all = named.len();
    if all > SIZE_NAMED {
        named.sort_by_key(|&h| (std::cmp::Reverse(net.populations[h].len()), h));
        named.truncate(SIZE_NAMED);
        named.sort();
    }
    for &h in &named {
        let pop = &net.populations[h];
        if !std::ptr::eq(pop, largest) {
            d = d.with_secondary(pop.span, format!("`{}`: {} neurons", pop.name, pop.len()));
        }
    }
    let mut list: Vec<String> = named
        .iter()
        .map(|&h| format!("{} {}", net.populations[h].name, net.populations[h].len()))
        .collect();
    if all > SIZE_NAMED {
        let shown: u64 = named
            .iter()
            .map(|&h| u64::from(net.populations[h].len()))
            .sum();
        list.push(format!(
            "{} more populations of {} neurons",
            all - SIZE_NAMED,
            total.saturating_sub(shown)
        ));
    }
    errs.push(d.with_note(format!(
        "populations: {} = {total} > {}",
        list.join(" + "),
        spec.neurons
    )));
}

/// How many populations the too-many-neurons error (E1001) names.
const SIZE_NAMED: usize = 8;

fn check_pins(net: &Network, target: &dyn Target, errs: &mut Vec<Diagnostic>) {
    let spec = target.spec();
    let mut taken: Vec<(u32, u32, Span, &str)> = Vec::new();
    for (_, pop) in net.populations.iter() {
        let Some(pin) = pop.pin else { continue };
        let end = u64::from(pin.first) + u64::from(pin.count);
        if pin.count != pop.len() {
            errs.push(
                Diagnostic::error(
                    codes::E1010,
                    format!(
                        "pin of `{}` covers {} neurons but the population has {}",
                        pop.name,
                        pin.count,
                        pop.len()
                    ),
                    pin.span,
                    format!("{} physical neurons", pin.count),
                )
                .with_secondary(pop.span, format!("{} neurons declared here", pop.len())),
            );
        }
        if end > u64::from(spec.neurons) {
            errs.push(Diagnostic::error(
                codes::E1009,
                format!(
                    "pin of `{}` ends at {end} but {} has neurons 0..{}",
                    pop.name, spec.name, spec.neurons
                ),
                pin.span,
                "out of range",
            ));
            continue;
        }
        for &(f, e, span, other) in &taken {
            if pin.first < e && f < end as u32 {
                errs.push(
                    Diagnostic::error(
                        codes::E1011,
                        format!("pins of `{}` and `{other}` overlap", pop.name),
                        pin.span,
                        format!("{}..{end}", pin.first),
                    )
                    .with_secondary(span, format!("`{other}` pinned to {f}..{e}")),
                );
            }
        }
        taken.push((pin.first, end as u32, pin.span, &pop.name));
    }
}

fn check_settings(net: &Network, target: &dyn Target, errs: &mut Vec<Diagnostic>) {
    if target.spec().per_neuron_tau_select {
        return;
    }
    for (_, pop) in net.populations.iter() {
        if pop.settings.tau != TauSelect::Default {
            errs.push(Diagnostic::error(
                codes::E1012,
                format!(
                    "`{}` selects the alternative leak but {} has one leak for all neurons",
                    pop.name,
                    target.spec().name
                ),
                pop.span,
                "per-neuron time constant not available",
            ));
        }
    }
}

fn syn_span(net: &Network, s: SynapseId) -> Span {
    net.projections[net.synapses[s].projection].span
}

fn check_synapses(
    net: &Network,
    target: &dyn Target,
    errs: &mut Vec<Diagnostic>,
) -> (Vec<SynapseId>, SynapseCounts) {
    let spec = target.spec();
    let mut seen: BTreeMap<(ArrayKind, NeuronId, NeuronId), SynapseId> = BTreeMap::new();
    let mut duplicates = Vec::new();
    let mut counts = SynapseCounts::default();
    // One error per projection and kind: a wrong all-to-all would otherwise repeat N² times.
    let mut reported: BTreeMap<(crate::ir::ProjectionId, codes::Code), ()> = BTreeMap::new();
    let mut report =
        |errs: &mut Vec<Diagnostic>, s: SynapseId, code: codes::Code, d: Diagnostic| {
            if reported
                .insert((net.synapses[s].projection, code), ())
                .is_none()
            {
                errs.push(d);
            }
        };
    for (s, syn) in net.synapses.iter() {
        let span = syn_span(net, s);
        let proj = &net.projections[syn.projection].name;
        if let Weight::Level(l) = syn.weight {
            let max = spec.levels(l < 0);
            if l == 0 || l.unsigned_abs() > max {
                let d = Diagnostic::error(
                    codes::E1013,
                    format!("weight level {l} of `{proj}` is not one of ±1..±{max}"),
                    span,
                    "level out of range",
                );
                report(errs, s, codes::E1013, d);
            }
        }
        if let Weight::Real(w) = syn.weight
            && (w == 0.0 || !w.is_finite())
        {
            let d = Diagnostic::error(
                codes::E1013,
                format!("weight {w} of `{proj}` must be finite and non-zero"),
                span,
                "invalid weight",
            );
            report(errs, s, codes::E1013, d);
        }
        if syn.array == ArrayKind::Plastic {
            match &spec.plastic_array {
                None => {
                    let d = Diagnostic::error(
                        codes::E1006,
                        format!(
                            "`{proj}` is plastic but {} has no plastic synapses",
                            spec.name
                        ),
                        span,
                        "plastic projection",
                    );
                    report(errs, s, codes::E1006, d);
                }
                Some(a) if a.excitatory_only && syn.weight.is_inhibitory() => {
                    let d = Diagnostic::error(
                        codes::E1007,
                        format!(
                            "`{proj}` is inhibitory but the {} array is excitatory only",
                            a.name
                        ),
                        span,
                        "inhibitory plastic projection",
                    )
                    .with_note("make the plastic projection excitatory, or use a static one");
                    report(errs, s, codes::E1007, d);
                }
                Some(_) => {}
            }
        }
        let key = (syn.array, syn.pre, syn.post);
        if let Some(&first) = seen.get(&key) {
            let f = net.synapses[first];
            if f.weight == syn.weight {
                duplicates.push(s);
                continue;
            }
            let (code, what) = if f.weight.is_inhibitory() != syn.weight.is_inhibitory() {
                (codes::E1004, "both excitatory and inhibitory")
            } else {
                (codes::E1003, "twice with different weights")
            };
            let d = Diagnostic::error(
                code,
                format!(
                    "{} -> {} is connected {what} on the {} array",
                    neuron_name(net, syn.pre),
                    neuron_name(net, syn.post),
                    syn.array
                ),
                span,
                format!("weight {}", syn.weight),
            )
            .with_secondary(syn_span(net, first), format!("weight {} here", f.weight))
            .with_note("the chip has one synapse per (pre, post) pair and array");
            report(errs, s, code, d);
            continue;
        }
        seen.insert(key, s);
        match (syn.array, syn.weight.is_inhibitory()) {
            (ArrayKind::Static, false) => counts.static_exc += 1,
            (ArrayKind::Static, true) => counts.static_inh += 1,
            (ArrayKind::Plastic, _) => counts.plastic += 1,
        }
    }
    (duplicates, counts)
}

fn check_fan_in(
    net: &Network,
    target: &dyn Target,
    duplicates: &[SynapseId],
    errs: &mut Vec<Diagnostic>,
) -> (Vec<u32>, Vec<u32>) {
    let spec = target.spec();
    let nn = net.neurons.len();
    let mut fan = [vec![0u32; nn], vec![0u32; nn]];
    let mut last_syn: Vec<[Option<SynapseId>; 2]> = vec![[None, None]; nn];
    for (s, syn) in net.synapses.iter() {
        if duplicates.binary_search(&s).is_ok() {
            continue;
        }
        let a = usize::from(syn.array == ArrayKind::Plastic);
        fan[a][syn.post.index()] += 1;
        last_syn[syn.post.index()][a] = Some(s);
    }
    let arrays = [Some(&spec.static_array), spec.plastic_array.as_ref()];
    for (a, array) in arrays.iter().enumerate() {
        let Some(array) = array else { continue };
        let Some(max) = array.max_fan_in else {
            continue;
        };
        // One diagnostic per projection that overflows a neuron (at its first such neuron),
        // so an all-to-all onto a large population does not repeat the same error.
        let mut per_proj: BTreeMap<crate::ir::ProjectionId, (usize, u32, SynapseId, u32)> =
            BTreeMap::new();
        for (n, &f) in fan[a].iter().enumerate() {
            if f > max
                && let Some(s) = last_syn[n][a]
            {
                per_proj
                    .entry(net.synapses[s].projection)
                    .and_modify(|e| e.3 += 1)
                    .or_insert((n, f, s, 1));
            }
        }
        for (_, (n, f, s, count)) in per_proj {
            let mut d = Diagnostic::error(
                codes::E1008,
                format!(
                    "{} receives {f} synapses on the {} array, at most {max} fit",
                    neuron_name(net, NeuronId::from_index(n)),
                    array.name
                ),
                syn_span(net, s),
                "the last one is added here",
            );
            if count > 1 {
                d = d.with_note(format!("{} more neurons exceed the limit here", count - 1));
            }
            errs.push(d);
        }
    }
    let [s, p] = fan;
    (s, p)
}

fn check_inputs(net: &Network, target: &dyn Target, errs: &mut Vec<Diagnostic>) -> Vec<u8> {
    let spec = target.spec();
    // (neuron, polarity) -> distinct streams in first-seen order, with the first route of each;
    // and for every route, the index of its stream in that list.
    type Streams = Vec<((crate::ir::InputSource, u64), InputId)>;
    let mut per: BTreeMap<(NeuronId, Polarity), Streams> = BTreeMap::new();
    let mut stream_of = vec![0usize; net.inputs.len()];
    for (i, r) in net.inputs.iter() {
        if !(r.rate_hz.is_finite() && r.rate_hz > 0.0) {
            errs.push(Diagnostic::error(
                codes::E1014,
                format!("input rate {} Hz must be finite and positive", r.rate_hz),
                r.span,
                "invalid rate",
            ));
        }
        let streams = per.entry((r.target, r.polarity)).or_default();
        let key = (r.source, r.rate_hz.to_bits());
        stream_of[i.index()] = match streams.iter().position(|(k, _)| *k == key) {
            Some(k) => k,
            None => {
                streams.push((key, i));
                streams.len() - 1
            }
        };
    }
    // Row of every stream: requested rows first, then the lowest free rows in stream order.
    let mut stream_rows: BTreeMap<(NeuronId, Polarity), Vec<u8>> = BTreeMap::new();
    for (&(n, pol), streams) in &per {
        let max = spec.virtual_rows(pol == Polarity::Inh);
        let mut owner: Vec<Option<InputId>> = vec![None; usize::from(max)];
        let mut row_of: Vec<Option<u8>> = vec![None; streams.len()];
        for (i, r) in net
            .inputs
            .iter()
            .filter(|(_, r)| r.target == n && r.polarity == pol)
        {
            let Some(want) = r.row else { continue };
            let si = stream_of[i.index()];
            // A construct stimulating many neurons reports a bad row once, at its first neuron.
            if errs.iter().any(|d| {
                [codes::E1015.id, codes::E1016.id].contains(&d.code) && d.primary.span == r.span
            }) {
                continue;
            }
            if want >= max {
                errs.push(Diagnostic::error(
                    codes::E1015,
                    format!(
                        "virtual {pol} row {want} does not exist, {} has rows 0..{max}",
                        spec.name
                    ),
                    r.span,
                    "row out of range",
                ));
            } else if row_of[si].is_some_and(|k| k != want) {
                errs.push(Diagnostic::error(
                    codes::E1016,
                    format!(
                        "one input stream onto {} asks for two virtual rows",
                        neuron_name(net, n)
                    ),
                    r.span,
                    format!("row {want}"),
                ));
            } else if let Some(other) =
                owner[usize::from(want)].filter(|&o| stream_of[o.index()] != si)
            {
                errs.push(
                    Diagnostic::error(
                        codes::E1016,
                        format!(
                            "two input streams onto {} ask for virtual {pol} row {want}",
                            neuron_name(net, n)
                        ),
                        r.span,
                        format!("row {want}"),
                    )
                    .with_secondary(net.inputs[other].span, "also asks for it"),
                );
            } else {
                owner[usize::from(want)] = Some(i);
                row_of[si] = Some(want);
            }
        }
        let mut next = 0u8;
        for slot in row_of.iter_mut().filter(|r| r.is_none()) {
            while usize::from(next) < owner.len() && owner[usize::from(next)].is_some() {
                next += 1;
            }
            *slot = Some(next);
            next = next.saturating_add(1);
        }
        stream_rows.insert(
            (n, pol),
            row_of.into_iter().map(|r| r.unwrap_or(u8::MAX)).collect(),
        );
    }
    let rows: Vec<u8> = net
        .inputs
        .iter()
        .map(|(i, r)| stream_rows[&(r.target, r.polarity)][stream_of[i.index()]])
        .collect();
    for ((n, pol), streams) in &per {
        let max = spec.virtual_rows(*pol == Polarity::Inh);
        if streams.len() <= usize::from(max) {
            continue;
        }
        let (_, extra) = streams[usize::from(max)];
        let mut d = Diagnostic::error(
            codes::E1005,
            format!(
                "{} receives {} distinct {pol} input streams but has {max} virtual {pol} synapses",
                neuron_name(net, *n),
                streams.len()
            ),
            net.inputs[extra].span,
            format!("stream {} of {}", usize::from(max) + 1, streams.len()),
        );
        for ((src, _), first) in streams.iter().take(usize::from(max)) {
            let r = &net.inputs[*first];
            d = d.with_secondary(
                r.span,
                format!("{} at {} Hz", source_name(net, src), r.rate_hz),
            );
        }
        errs.push(d.with_note(
            "streams differ by source or rate; merge some or spread them over more neurons",
        ));
    }
    rows
}
