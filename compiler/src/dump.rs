//! Stable, hand-written text forms of every compiler stage (Cranelift `write.rs` style): one
//! item per line, in handle order, ids printed as the dumps name them (`pop3`, `n17`, `s4`,
//! `phys204`), numbers rounded to fixed decimals so snapshots do not churn on float noise.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::arena::Handle;
use crate::ir::{
    ArrayKind, CommandKind, GateMode, LevelCurrents, Network, PlaceStrategy, Placement, PopRole,
    ProjectionId, Quantized, RateStats, Weight,
};
use crate::profile::MismatchProfile;
use crate::quant::plastic_units;
use crate::validate::{NetworkInfo, neuron_name};

/// Rounds to `d` decimals, printing `-0` as `0`.
fn r(x: f64, d: usize) -> String {
    let s = format!("{:.*}", d, x + 0.0);
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_owned()
    } else {
        s
    }
}

/// The IR, item by item.
pub fn network(net: &Network) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "network: {} populations, {} neurons, {} synapses, {} projections, {} input routes",
        net.populations.len(),
        net.neurons.len(),
        net.synapses.len(),
        net.projections.len(),
        net.inputs.len()
    );
    for (h, p) in net.populations.iter() {
        let role = match p.role {
            PopRole::Regular => "regular".to_owned(),
            PopRole::Auxiliary(k) => format!("auxiliary({k:?})"),
        };
        let end = p.first.index() + p.len() as usize;
        let _ = write!(
            o,
            "{h} {} {} n{}..n{end} {role} tau={:?}",
            p.name,
            p.shape,
            p.first.index(),
            p.settings.tau
        );
        if let Some(pin) = p.pin {
            let _ = write!(o, " pin={}..{}", pin.first, pin.first + pin.count);
        }
        o.push('\n');
    }
    for (h, j) in net.projections.iter() {
        let _ = writeln!(o, "{h} {:?} \"{}\"", j.kind, j.name);
        for (s, syn) in net.synapses.iter().filter(|(_, s)| s.projection == h) {
            let _ = write!(
                o,
                "  {s} {} -> {} {} {}",
                neuron_name(net, syn.pre),
                neuron_name(net, syn.post),
                syn.array,
                syn.weight
            );
            if let Some(init) = syn.plastic_init {
                let _ = write!(o, " init={init:?}");
            }
            o.push('\n');
        }
    }
    for (h, i) in net.inputs.iter() {
        let src = match i.source {
            crate::ir::InputSource::SensorBin { sensor, bin } => {
                format!("{}.bin{bin}", net.sensors[sensor].name)
            }
            crate::ir::InputSource::Command {
                command,
                value: Some(v),
            } => format!("{}={v}", net.commands[command].name),
            crate::ir::InputSource::Command {
                command,
                value: None,
            } => net.commands[command].name.clone(),
            crate::ir::InputSource::Tonic => "tonic".into(),
        };
        let _ = writeln!(
            o,
            "{h} {src} -> {} {} {} Hz",
            neuron_name(net, i.target),
            i.polarity,
            r(i.rate_hz, 1)
        );
    }
    for (h, s) in net.sensors.iter() {
        let _ = writeln!(
            o,
            "{h} {}: {} {}..{} in {} bins",
            s.name,
            s.channel,
            r(s.lo, 3),
            r(s.hi, 3),
            s.bins
        );
    }
    for (h, c) in net.commands.iter() {
        let kind = match c.kind {
            CommandKind::Select { size } => format!("select of {size}"),
            CommandKind::Switch => "switch".into(),
        };
        let _ = writeln!(o, "{h} {}: {kind}", c.name);
    }
    for (h, out) in net.outputs.iter() {
        let ns: Vec<String> = out.neurons.iter().map(|&n| neuron_name(net, n)).collect();
        let _ = write!(
            o,
            "{h} {}: count [{}] per {} s x {}",
            out.name,
            ns.join(" "),
            r(out.window_s, 3),
            r(out.gain, 3)
        );
        if out.offset != 0.0 {
            let sign = if out.offset < 0.0 { '-' } else { '+' };
            let _ = write!(o, " {sign} {}", r(out.offset.abs(), 3));
        }
        if let Some((lo, hi)) = out.clamp {
            let _ = write!(o, " clamp {}..{}", r(lo, 3), r(hi, 3));
        }
        o.push('\n');
    }
    for (h, p) in net.params.iter() {
        let _ = writeln!(o, "{h} {} = {:e} {}", p.name, p.value, p.unit);
    }
    for (h, g) in net.gates.iter() {
        let ns: Vec<String> = g
            .gate_neurons
            .iter()
            .map(|&n| neuron_name(net, n))
            .collect();
        let mode = match g.mode {
            GateMode::WhenActive => "when active",
            GateMode::WhenSilent => "when silent",
        };
        let _ = write!(o, "{h} {} {mode} [{}]", g.projection, ns.join(" "));
        if let Some(inv) = g.inverter {
            let _ = write!(o, " inverter {inv}");
        }
        o.push('\n');
    }
    o
}

/// The validation facts.
pub fn info(net: &Network, info: &NetworkInfo) -> String {
    let mut o = String::new();
    let c = info.counts;
    let _ = writeln!(
        o,
        "info: {} neurons; static {} exc + {} inh, plastic {}; {} duplicates merged",
        info.neurons,
        c.static_exc,
        c.static_inh,
        c.plastic,
        info.duplicates.len()
    );
    for (n, _) in net.neurons.iter() {
        let (s, p) = (
            info.fan_in_static[n.index()],
            info.fan_in_plastic[n.index()],
        );
        if s + p > 0 {
            let _ = writeln!(
                o,
                "{n} {}: fan-in static {s} plastic {p}",
                neuron_name(net, n)
            );
        }
    }
    for (h, i) in net.inputs.iter() {
        let _ = writeln!(
            o,
            "{h} -> {} virtual {} row {}",
            neuron_name(net, i.target),
            i.polarity,
            info.input_rows[h.index()]
        );
    }
    o
}

fn stats(s: &RateStats) -> String {
    format!(
        "mean {} Hz, std {} Hz, range {} Hz",
        r(s.mean, 2),
        r(s.std, 2),
        r(s.range, 2)
    )
}

/// The placement: a table per population and the chip-wide spread for comparison.
pub fn placement(net: &Network, p: &Placement, profile: &MismatchProfile) -> String {
    let mut o = String::new();
    let strategy = match p.strategy {
        PlaceStrategy::Mismatch => "mismatch",
        PlaceStrategy::Naive => "naive",
    };
    let _ = writeln!(
        o,
        "placement: strategy {strategy}, seed {}, profile `{}`, objective {} Hz^2",
        p.seed,
        profile.chip,
        r(p.objective, 2)
    );
    let _ = writeln!(
        o,
        "chip: {} usable neurons, {}",
        p.chip.count,
        stats(&p.chip)
    );
    for c in &p.pops {
        let pop = &net.populations[c.pop];
        let _ = writeln!(
            o,
            "{} {}: {} neurons, {}, flagged {}",
            c.pop,
            pop.name,
            c.stats.count,
            stats(&c.stats),
            c.flagged
        );
        for n in pop.neurons() {
            let ph = p.phys[n.index()];
            let rate = profile
                .neurons
                .get(ph as usize)
                .map_or(f64::NAN, |x| x.rate_hz);
            let _ = writeln!(
                o,
                "  {} {n} -> phys{ph} {} Hz",
                neuron_name(net, n),
                r(rate, 2)
            );
        }
    }
    o
}

fn currents(name: &str, c: &LevelCurrents) -> String {
    let b: Vec<String> = c.branches.iter().map(|&w| r(w, 4)).collect();
    let l: Vec<String> = c.levels().iter().map(|&w| r(w, 4)).collect();
    format!(
        "{name}: base {} branches [{}] -> levels [{}]",
        r(c.base, 4),
        b.join(" "),
        l.join(" ")
    )
}

/// The quantisation: chosen currents, report per projection, level of every synapse.
pub fn quantized(net: &Network, q: &Quantized) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "{}", currents("exc", &q.exc));
    let _ = writeln!(o, "{}", currents("inh", &q.inh));
    // Each projection's lines, so that plastic projections (no levels: their potentiated
    // weight instead) come in handle order among the static ones.
    let mut lines: BTreeMap<ProjectionId, String> = BTreeMap::new();
    for rep in &q.reports {
        let o = lines.entry(rep.projection).or_default();
        let used: Vec<String> = rep.levels_used.iter().map(|l| format!("{l:+}")).collect();
        let _ = writeln!(
            o,
            "{} \"{}\": {} synapses, levels [{}], max abs error {}, max rel error {}%, merged {}",
            rep.projection,
            net.projections[rep.projection].name,
            rep.synapses,
            used.join(" "),
            r(rep.max_abs_error, 4),
            r(100.0 * rep.max_rel_error, 2),
            rep.merged
        );
        let ls: Vec<String> = net
            .synapses
            .iter()
            .filter(|(_, s)| s.projection == rep.projection)
            .map(|(h, _)| format!("{h}:{:+}", q.levels[h.index()]))
            .collect();
        for chunk in ls.chunks(12) {
            let _ = writeln!(o, "  {}", chunk.join(" "));
        }
    }
    let mut plastic: BTreeMap<ProjectionId, (u32, Weight)> = BTreeMap::new();
    for (_, s) in net
        .synapses
        .iter()
        .filter(|(_, s)| s.array == ArrayKind::Plastic)
    {
        plastic.entry(s.projection).or_insert((0, s.weight)).0 += 1;
    }
    for (h, (n, w)) in plastic {
        let units = plastic_units(w, &q.exc).map_or_else(|| "none".into(), |u| r(u, 4));
        let _ = writeln!(
            lines.entry(h).or_default(),
            "{h} \"{}\": {n} plastic synapses, potentiated weight {units} units",
            net.projections[h].name
        );
    }
    o.extend(lines.into_values());
    o
}
