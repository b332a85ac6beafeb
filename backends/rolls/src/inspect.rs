//! `snn inspect` and `snn diff` as library functions: a readable [`summary`], the documented
//! JSON form ([`to_json`], see `docs/image-format.md`), and a keyed [`diff`] of two images.
//! The CLI only prints what these return.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde_json::{Value, json};

use crate::aer::StpLatch;
use crate::image::{
    BiasOrigin, ChipImage, CommandKind, LTP_BROADCAST, LTP_CONNECT, LTP_HIGH, PopShape,
    RouteSource, stp_level,
};
use crate::spec::{self, TauSelect};
use crate::text::hex;

fn shape_text(s: PopShape) -> String {
    match s {
        PopShape::D1(n) => format!("[{n}]"),
        PopShape::D2(r, c) => format!("[{r}x{c}]"),
    }
}

fn source_text(s: &RouteSource) -> String {
    match s {
        RouteSource::Tonic => "tonic".into(),
        RouteSource::Sensor { sensor, bin } => format!("sensor {sensor} bin {bin}"),
        RouteSource::Command {
            command,
            value: Some(v),
        } => format!("command {command} = {v}"),
        RouteSource::Command {
            command,
            value: None,
        } => format!("command {command}"),
    }
}

fn ltp_text(bits: u8) -> String {
    let mut parts = Vec::new();
    if bits & LTP_CONNECT != 0 {
        parts.push("connect");
    }
    if bits & LTP_BROADCAST != 0 {
        parts.push("broadcast");
    }
    parts.push(if bits & LTP_HIGH != 0 { "high" } else { "low" });
    parts.join(" ")
}

fn stp_text(bits: u8) -> String {
    let latches: Vec<&str> = StpLatch::ALL
        .iter()
        .filter(|l| bits & (1 << l.index()) != 0)
        .map(|l| l.name())
        .collect();
    format!(
        "level {:+} ({})",
        stp_level(bits).level(),
        latches.join(" ")
    )
}

/// The readable summary `snn inspect` prints: provenance, neurons used, synapses per array,
/// the biases set by the program, the placement table by population, routes and taps.
pub fn summary(img: &ChipImage) -> String {
    let mut o = String::new();
    let m = &img.meta;
    let rev = img.reverse_map();
    let name = |n: u8| {
        img.logical_name(&rev, n)
            .unwrap_or_else(|| format!("phys{n}"))
    };
    // Writing into a String cannot fail; results are ignored for that reason.
    let _ = writeln!(
        o,
        "ROLLS image v{} (compiler {}, source {}, profile {:?}, seed {}, placement {})",
        m.format_version,
        m.compiler_version,
        &hex(&m.source_hash)[..12],
        m.profile_chip_id,
        m.seed,
        m.placement.name()
    );
    let tau1 = img
        .neurons
        .iter()
        .filter(|n| n.tau == TauSelect::Alternative)
        .count();
    let _ = writeln!(
        o,
        "neurons used: {} of {} ({tau1} on tau1)",
        img.neurons_used(),
        spec::NEURONS
    );
    let mut levels: BTreeMap<i8, usize> = BTreeMap::new();
    for (post, pre, _) in img.stp.iter_set() {
        *levels.entry(img.stp_level(post, pre)).or_default() += 1;
    }
    let by_level: Vec<String> = levels.iter().map(|(l, n)| format!("{l:+}: {n}")).collect();
    let _ = writeln!(
        o,
        "synapses: non-plastic {} ({}), plastic {} ({} high)",
        img.stp.count_set(),
        by_level.join(", "),
        img.ltp.count_set(),
        img.ltp.iter_set().filter(|c| c.2 & LTP_HIGH != 0).count()
    );
    let set: Vec<_> = img
        .biases
        .iter()
        .filter(|b| b.origin != BiasOrigin::Default)
        .collect();
    let _ = writeln!(
        o,
        "biases: {} set by the program, {} at defaults",
        set.len(),
        img.biases.len() - set.len()
    );
    for b in set {
        let _ = writeln!(
            o,
            "  {:<18} {:>12.4e} A  (coarse {} fine {}, {})",
            spec::bias_name(b.id),
            b.current,
            b.code.coarse,
            b.code.fine,
            b.origin.name()
        );
    }
    let _ = writeln!(o, "placement ({} populations):", m.populations.len());
    for p in &m.populations {
        let map: Vec<String> = (0u32..)
            .zip(&p.phys)
            .map(|(i, n)| format!("{}->{n}", p.shape.index_label(i)))
            .collect();
        let aux = if p.auxiliary { " (aux)" } else { "" };
        let _ = writeln!(
            o,
            "  {:<14} {:<7} {}{aux}",
            p.name,
            shape_text(p.shape),
            map.join(" ")
        );
    }
    let _ = writeln!(o, "routes ({}):", img.routes.len());
    for r in &img.routes {
        let _ = writeln!(
            o,
            "  {} -> {} (phys {}) row {} at {} Hz",
            source_text(&r.source),
            name(r.neuron),
            r.neuron,
            r.row,
            r.rate_hz
        );
    }
    let _ = writeln!(o, "taps ({}):", img.taps.len());
    for t in &img.taps {
        let ns: Vec<String> = t.neurons.iter().map(|&n| name(n)).collect();
        let clamp = t
            .clamp
            .map_or(String::new(), |(lo, hi)| format!(", clamp {lo}..{hi}"));
        let _ = writeln!(
            o,
            "  {}: count {} over {} s x {}{clamp}",
            t.motor,
            ns.join(" "),
            t.window_s,
            t.gain
        );
    }
    o
}

/// The JSON form of `snn inspect --json` (documented in `docs/image-format.md`).
pub fn to_json(img: &ChipImage) -> Value {
    let rev = img.reverse_map();
    let name = |n: u8| img.logical_name(&rev, n).map_or(Value::Null, Value::String);
    let m = &img.meta;
    let populations: Vec<Value> = m
        .populations
        .iter()
        .map(|p| {
            let shape = match p.shape {
                PopShape::D1(n) => json!([n]),
                PopShape::D2(r, c) => json!([r, c]),
            };
            let neurons: Vec<Value> = (0u32..)
                .zip(&p.phys)
                .map(|(i, &n)| json!({"index": i, "label": p.shape.index_label(i), "phys": n}))
                .collect();
            json!({"name": p.name, "shape": shape, "auxiliary": p.auxiliary, "neurons": neurons})
        })
        .collect();
    let mut synapses: Vec<Value> = img
        .stp
        .iter_set()
        .map(|(post, pre, bits)| {
            json!({"pre": pre, "post": post, "pre_name": name(pre), "post_name": name(post),
                   "array": "non-plastic", "level": stp_level(bits).level(),
                   "broadcast": bits & (1 << StpLatch::Broadcast.index()) != 0})
        })
        .collect();
    synapses.extend(img.ltp.iter_set().map(|(post, pre, bits)| {
        json!({"pre": pre, "post": post, "pre_name": name(pre), "post_name": name(post),
               "array": "plastic", "level": null, "connect": bits & LTP_CONNECT != 0,
               "broadcast": bits & LTP_BROADCAST != 0,
               "state": if bits & LTP_HIGH != 0 { "high" } else { "low" }})
    }));
    let biases: Vec<Value> = img
        .biases
        .iter()
        .map(|b| {
            json!({"id": b.id, "name": spec::bias_name(b.id), "current": b.current,
                   "code_current": b.code_current(), "coarse": b.code.coarse, "fine": b.code.fine,
                   "high": b.code.high, "ntype": b.code.ntype, "cascode": b.code.cascode,
                   "enable": b.code.enable, "origin": b.origin.name()})
        })
        .collect();
    let neurons: Vec<Value> = (0u8..=255)
        .zip(&img.neurons)
        .filter_map(|(n, s)| {
            let (_, tau) = s.listed_words()?;
            Some(json!({"phys": n, "used": s.used, "tau": tau, "name": name(n)}))
        })
        .collect();
    let routes: Vec<Value> = img
        .routes
        .iter()
        .map(|r| {
            let source = match &r.source {
                RouteSource::Tonic => json!({"kind": "tonic"}),
                RouteSource::Sensor { sensor, bin } => {
                    json!({"kind": "sensor", "sensor": sensor, "bin": bin})
                }
                RouteSource::Command { command, value } => {
                    json!({"kind": "command", "command": command, "value": value})
                }
            };
            json!({"source": source, "neuron": r.neuron, "name": name(r.neuron), "row": r.row,
                   "rate_hz": r.rate_hz})
        })
        .collect();
    let taps: Vec<Value> = img
        .taps
        .iter()
        .map(|t| {
            json!({"motor": t.motor, "neurons": t.neurons, "window_s": t.window_s,
                   "gain": t.gain, "clamp": t.clamp.map(|(lo, hi)| vec![lo, hi])})
        })
        .collect();
    let sensors: Vec<Value> = img
        .sensors
        .iter()
        .map(|s| json!({"name": s.name, "channel": s.channel, "lo": s.lo, "hi": s.hi, "bins": s.bins}))
        .collect();
    let commands: Vec<Value> = img
        .commands
        .iter()
        .map(|c| match c.kind {
            CommandKind::Select(n) => json!({"name": c.name, "kind": "select", "size": n}),
            CommandKind::Switch => json!({"name": c.name, "kind": "switch", "size": null}),
        })
        .collect();
    json!({
        "format_version": m.format_version,
        "meta": {"compiler_version": m.compiler_version, "source_hash": hex(&m.source_hash),
                 "profile_chip_id": m.profile_chip_id, "seed": m.seed,
                 "placement": m.placement.name()},
        "neurons_used": img.neurons_used(),
        "neurons": neurons,
        "populations": populations,
        "synapses": synapses,
        "biases": biases,
        "sensors": sensors,
        "commands": commands,
        "routes": routes,
        "taps": taps,
    })
}

/// Every item of an image as `kind key -> value`, for [`diff`]. The keys name neurons by
/// physical number, so that the same cell of two images is one item.
fn items(img: &ChipImage) -> BTreeMap<String, String> {
    let mut it = BTreeMap::new();
    let m = &img.meta;
    it.insert("meta compiler".into(), m.compiler_version.clone());
    it.insert("meta source".into(), hex(&m.source_hash));
    it.insert("meta profile".into(), format!("{:?}", m.profile_chip_id));
    it.insert("meta seed".into(), m.seed.to_string());
    it.insert("meta placement".into(), m.placement.name().into());
    for p in &m.populations {
        let phys: Vec<String> = p.phys.iter().map(u8::to_string).collect();
        it.insert(
            format!("population {}", p.name),
            format!("{} on {}", shape_text(p.shape), phys.join(" ")),
        );
    }
    for b in &img.biases {
        it.insert(
            format!("bias {:02} {}", b.id, spec::bias_name(b.id)),
            format!(
                "{:e} A (coarse {} fine {} {}, {})",
                b.current,
                b.code.coarse,
                b.code.fine,
                b.code.flag_words().join(" "),
                b.origin.name()
            ),
        );
    }
    for (n, s) in (0u8..=255).zip(&img.neurons) {
        if let Some((used, tau)) = s.listed_words() {
            it.insert(format!("neuron {n:03}"), format!("{used} {tau}"));
        }
    }
    for (post, pre, bits) in img.stp.iter_set() {
        it.insert(format!("non-plastic {pre:03} -> {post:03}"), stp_text(bits));
    }
    for (post, pre, bits) in img.ltp.iter_set() {
        it.insert(format!("plastic {pre:03} -> {post:03}"), ltp_text(bits));
    }
    for s in &img.sensors {
        it.insert(
            format!("sensor {}", s.name),
            format!("{} {}..{} in {} bins", s.channel, s.lo, s.hi, s.bins),
        );
    }
    for c in &img.commands {
        let kind = match c.kind {
            CommandKind::Select(n) => format!("select {n}"),
            CommandKind::Switch => "switch".into(),
        };
        it.insert(format!("command {}", c.name), kind);
    }
    for r in &img.routes {
        let mut key = format!(
            "route {} -> {} row {}",
            source_text(&r.source),
            r.neuron,
            r.row
        );
        // A repeated route gets a counter so no item is hidden by another.
        let mut k = 2;
        while it.contains_key(&key) {
            key = format!(
                "route {} -> {} row {} #{k}",
                source_text(&r.source),
                r.neuron,
                r.row
            );
            k += 1;
        }
        it.insert(key, format!("{} Hz", r.rate_hz));
    }
    for t in &img.taps {
        let ns: Vec<String> = t.neurons.iter().map(u8::to_string).collect();
        let clamp = t
            .clamp
            .map_or(String::new(), |(lo, hi)| format!(" clamp {lo}..{hi}"));
        it.insert(
            format!("tap {}", t.motor),
            format!("{} over {} s x {}{clamp}", ns.join(" "), t.window_s, t.gain),
        );
    }
    it
}

/// How [`diff`] shows an item's key of image `img`: each physical neuron of a neuron, synapse
/// or route item followed by the logical neuron placed there (`020 fb[0] -> 030 m[0]`).
fn shown(key: &str, img: &ChipImage, rev: &[Option<(usize, u32)>]) -> String {
    let named = |n: &str| match n.parse::<u8>().ok().and_then(|n| img.logical_name(rev, n)) {
        Some(name) => format!("{n} {name}"),
        None => n.to_string(),
    };
    let words: Vec<&str> = key.split(' ').collect();
    let mut out: Vec<String> = words.iter().map(|w| (*w).to_string()).collect();
    match words.as_slice() {
        ["neuron", n] => out[1] = named(n),
        ["non-plastic" | "plastic", pre, "->", post] => {
            out[1] = named(pre);
            out[3] = named(post);
        }
        ["route", ..] => {
            // `route SOURCE... -> N row R [#k]`: the neuron follows the last arrow.
            if let Some(at) = words.iter().rposition(|w| *w == "->")
                && let Some(n) = words.get(at + 1)
            {
                out[at + 1] = named(n);
            }
        }
        _ => {}
    }
    out.join(" ")
}

/// What changed from `a` to `b`, one readable line per item, in a stable (sorted) order:
/// `changed KEY: OLD -> NEW`, `added KEY: NEW`, `removed KEY: OLD`. Empty if equal. Neurons,
/// synapses and routes are keyed by physical neuron and shown with the logical neuron each
/// image places there (`removed non-plastic 020 fb[0] -> 030 m[0]: ...`); a changed item whose
/// neurons hold other logical neurons in `b` shows both (`... (in b: plastic 020 goal[1] ...)`).
pub fn diff(a: &ChipImage, b: &ChipImage) -> Vec<String> {
    let (ia, ib) = (items(a), items(b));
    let (ra, rb) = (a.reverse_map(), b.reverse_map());
    // Keyed order, so a changed, removed and added item of one kind appear together.
    let mut out: Vec<(&str, String)> = Vec::new();
    for (k, va) in &ia {
        match ib.get(k) {
            None => out.push((k, format!("removed {}: {va}", shown(k, a, &ra)))),
            Some(vb) if vb != va => {
                let (sa, sb) = (shown(k, a, &ra), shown(k, b, &rb));
                let label = if sa == sb {
                    sa
                } else {
                    format!("{sa} (in b: {sb})")
                };
                out.push((k, format!("changed {label}: {va} -> {vb}")));
            }
            Some(_) => {}
        }
    }
    for (k, vb) in &ib {
        if !ia.contains_key(k) {
            out.push((k, format!("added {}: {vb}", shown(k, b, &rb))));
        }
    }
    out.sort_by(|x, y| x.0.cmp(y.0));
    out.into_iter().map(|(_, line)| line).collect()
}
