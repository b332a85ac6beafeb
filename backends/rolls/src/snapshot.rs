//! Placement snapshots: a compiled program as text that reviews like code, for snapshot tests
//! of where populations land and how weights quantise (`snn snapshot`, docs/snapshots.md).
//!
//! The text depends only on the program's meaning, the profile, the seed, the placement
//! strategy and [`SNAPSHOT_FORMAT`]: no source path, comment, formatting or source hash enters
//! it, and every number is printed with fixed decimals (`{:.3}`, `{:.3e}`), never `{}` of a
//! float, so it is the same on every machine. Items are keyed by logical name; a change of a
//! weight, a size or a bias changes the lines of that projection, population or bias only.
//!
//! A Rust user asserts it with insta:
//!
//! ```
//! use snn_rolls::snapshot::{ProfileOrigin, compile_snapshot};
//! use snn_compiler::PlaceStrategy;
//! use snn_compiler::MismatchProfile;
//!
//! let src = "pop a[2] {\n    tonic 100 Hz;\n}\n";
//! let profile = MismatchProfile::ideal("ideal", 256, 100.0);
//! let text = compile_snapshot(src, &profile, &ProfileOrigin::ideal(), PlaceStrategy::Naive, 0)
//!     .expect("compiles");
//! assert!(text.contains("population a [2]\n  neurons: 0-1\n"), "{text}");
//! // insta::assert_snapshot!(text);
//! ```

use std::collections::BTreeMap;
use std::fmt::Write as _;

use snn_compiler::{
    ArrayKind, InputSource, PlaceStrategy, PopRole, ProjectionId, RateStats, Weight,
};
use snn_compiler::{Compiled, Handle};
use snn_compiler::{Drive, MismatchProfile, RateModel, Target, rate_stats};
use snn_lang::Diagnostic;

use crate::emit::compile_image;
use crate::image::ChipImage;
use crate::rates::RollsRates;
use crate::spec::{self, Rolls};

/// The version of the snapshot text. Bumped whenever the text of an unchanged program changes,
/// so that `snn snapshot` can say "format changed" instead of reporting every program.
pub const SNAPSHOT_FORMAT: u32 = 1;

/// The first line of every snapshot.
pub const SNAPSHOT_TITLE: &str = "snn placement snapshot";

/// The profile as a snapshot's header names it: the file's name (not its path, which differs
/// between machines) and the blake3 hash of its bytes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProfileOrigin {
    /// The file name, or `ideal` for the built-in ideal chip.
    pub name: String,
    /// Hex blake3 of the file's bytes, or `built-in`.
    pub hash: String,
}

impl ProfileOrigin {
    /// A profile read from a file named `name` with content `bytes`.
    pub fn file(name: impl Into<String>, bytes: &[u8]) -> Self {
        ProfileOrigin {
            name: name.into(),
            hash: blake3::hash(bytes).to_hex().to_string(),
        }
    }

    /// The built-in ideal chip (`snn compile` without `--profile`).
    pub fn ideal() -> Self {
        ProfileOrigin {
            name: "ideal".into(),
            hash: "built-in".into(),
        }
    }
}

/// Fixed decimals; `-0.000` prints as `0.000`.
fn fx(x: f64, d: usize) -> String {
    let s = format!("{:.*}", d, x);
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_owned(),
        _ => s,
    }
}

/// Signed fixed decimals (`+0.800`, `-1.250`).
fn signed(x: f64, d: usize) -> String {
    let s = fx(x, d);
    if s.starts_with('-') {
        s
    } else {
        format!("+{s}")
    }
}

/// Sorted numbers as compressed ranges: `0-15, 40, 42-47`.
pub fn ranges(nums: &[u32]) -> String {
    let mut out: Vec<String> = Vec::new();
    let mut i = 0;
    while i < nums.len() {
        let mut j = i;
        while j + 1 < nums.len() && nums[j + 1] == nums[j] + 1 {
            j += 1;
        }
        out.push(if i == j {
            nums[i].to_string()
        } else {
            format!("{}-{}", nums[i], nums[j])
        });
        i = j + 1;
    }
    out.join(", ")
}

fn strategy_name(s: PlaceStrategy) -> &'static str {
    match s {
        PlaceStrategy::Mismatch => "mismatch",
        PlaceStrategy::Naive => "naive",
    }
}

fn rate_line(label: &str, s: &RateStats) -> String {
    format!(
        "  {label}: {} ± {} Hz (range {} Hz)\n",
        fx(s.mean, 3),
        fx(s.std, 3),
        fx(s.range, 3)
    )
}

/// The snapshot text of a compiled program `c`, its image `img` (for the chip's biases) and
/// the `profile` it was placed with, named in the header by `origin`.
pub fn snapshot_text(
    c: &Compiled,
    img: &ChipImage,
    profile: &MismatchProfile,
    origin: &ProfileOrigin,
) -> String {
    let mut o = String::new();
    header(&mut o, c, origin);
    populations(&mut o, c, profile);
    projections(&mut o, c);
    biases(&mut o, img);
    o
}

fn header(o: &mut String, c: &Compiled, origin: &ProfileOrigin) {
    let _ = writeln!(o, "{SNAPSHOT_TITLE}");
    let _ = writeln!(o, "format: {SNAPSHOT_FORMAT}");
    let _ = writeln!(o, "snn: {}", env!("CARGO_PKG_VERSION"));
    let _ = writeln!(o, "target: {}", Rolls::new().spec().name);
    let _ = writeln!(o, "profile: {} (blake3 {})", origin.name, origin.hash);
    let _ = writeln!(o, "seed: {}", c.placement.seed);
    let _ = writeln!(o, "placement: {}", strategy_name(c.placement.strategy));
}

/// Per population: its physical neurons, their measured rates in the profile and, for a
/// population with always-on drives, the rate the model predicts under them.
fn populations(o: &mut String, c: &Compiled, profile: &MismatchProfile) {
    let net = &c.network;
    let model = RollsRates::for_program(net, &c.quantized);
    // Always-on drives per neuron; a neuron's share of them is what the model can predict
    // without knowing the rest of the network's activity.
    let mut tonic: BTreeMap<usize, Vec<Drive>> = BTreeMap::new();
    for (h, r) in net.inputs.iter() {
        if r.source == InputSource::Tonic {
            tonic
                .entry(r.target.index())
                .or_default()
                .push(Drive::Virtual {
                    polarity: r.polarity,
                    row: c.info.input_rows.get(h.index()).copied().unwrap_or(0),
                    rate_hz: r.rate_hz,
                });
        }
    }
    let measured = |ph: u32| profile.neurons.get(ph as usize).map_or(0.0, |n| n.rate_hz);
    for (_, pop) in net.populations.iter() {
        let aux = match pop.role {
            PopRole::Regular => "",
            PopRole::Auxiliary(_) => " auxiliary",
        };
        let _ = writeln!(o, "\npopulation {} {}{aux}", pop.name, pop.shape);
        let order: Vec<u32> = pop
            .neurons()
            .map(|n| c.placement.phys_of(n).unwrap_or(u32::MAX))
            .collect();
        let mut sorted = order.clone();
        sorted.sort_unstable();
        let _ = writeln!(o, "  neurons: {}", ranges(&sorted));
        if sorted != order {
            let _ = writeln!(o, "  order: {}", ranges(&order));
        }
        let rates: Vec<f64> = order.iter().map(|&ph| measured(ph)).collect();
        o.push_str(&rate_line("profile", &rate_stats(&rates)));
        let flag = |f: fn(&snn_compiler::NeuronProfile) -> bool| {
            let on = |ph: &u32| profile.neurons.get(*ph as usize).is_some_and(f);
            order.iter().filter(|ph| on(ph)).count()
        };
        let (hot, dead) = (flag(|n| n.hot), flag(|n| n.dead));
        if hot + dead > 0 {
            let _ = writeln!(o, "  flagged: {hot} hot, {dead} dead");
        }
        inputs(o, c, pop);
        let driven: Vec<_> = pop
            .neurons()
            .zip(&order)
            .filter_map(|(n, &ph)| tonic.get(&n.index()).map(|d| (d, ph)))
            .collect();
        if let Some(model) = &model
            && !driven.is_empty()
        {
            // The nominal neuron's rate, scaled by each neuron's measured rate relative to the
            // chip's mean: the profile's estimate of the spread the population will show.
            let chip_mean = c.placement.chip.mean;
            let tau = pop.settings.tau;
            let predicted: Vec<f64> = driven
                .iter()
                .map(|(d, ph)| {
                    let gain = if chip_mean > 0.0 {
                        measured(*ph) / chip_mean
                    } else {
                        1.0
                    };
                    model.rate_hz(tau, d) * gain
                })
                .collect();
            o.push_str(&rate_line("tonic", &rate_stats(&predicted)));
        }
    }
}

/// A population's external inputs, one line per source, polarity, virtual row and rate with
/// the number of routes: `input: command set_a exc row 0 at 500.000 Hz x4`.
fn inputs(o: &mut String, c: &Compiled, pop: &snn_compiler::Population) {
    let net = &c.network;
    let first = pop.first.index();
    let range = first..first + pop.len() as usize;
    let mut lines: BTreeMap<String, u32> = BTreeMap::new();
    for (h, r) in net.inputs.iter() {
        if !range.contains(&r.target.index()) {
            continue;
        }
        let source = match r.source {
            InputSource::Tonic => "tonic".to_owned(),
            InputSource::SensorBin { sensor, .. } => format!("sensor {}", net.sensors[sensor].name),
            InputSource::Command { command, .. } => {
                format!("command {}", net.commands[command].name)
            }
        };
        let row = c.info.input_rows.get(h.index()).copied().unwrap_or(0);
        let line = format!(
            "{source} {} row {row} at {} Hz",
            r.polarity,
            fx(r.rate_hz, 3)
        );
        *lines.entry(line).or_default() += 1;
    }
    for (line, n) in lines {
        let _ = writeln!(o, "  input: {line} x{n}");
    }
}

/// Per projection: each requested weight with the level it got, the realised weight and the
/// error, and the projection's worst errors; plastic projections give their potentiated weight.
fn projections(o: &mut String, c: &Compiled) {
    let net = &c.network;
    let q = &c.quantized;
    let (exc, inh) = (q.exc.levels(), q.inh.levels());
    let realised = |level: i8| {
        let k = usize::from(level.unsigned_abs()).saturating_sub(1);
        if level > 0 {
            exc.get(k).copied().unwrap_or(0.0)
        } else {
            -inh.get(k).copied().unwrap_or(0.0)
        }
    };
    let reports: BTreeMap<ProjectionId, _> = q.reports.iter().map(|r| (r.projection, r)).collect();
    for (h, proj) in net.projections.iter() {
        let syns: Vec<_> = net
            .synapses
            .iter()
            .filter(|(_, s)| s.projection == h)
            .collect();
        let plastic = syns
            .iter()
            .filter(|(_, s)| s.array == ArrayKind::Plastic)
            .count();
        let _ = writeln!(
            o,
            "\nprojection \"{}\": {} static, {plastic} plastic synapses",
            proj.name,
            syns.len() - plastic
        );
        // (requested weight text, level) -> (count, realised, error); sorted by text.
        let mut by_weight: BTreeMap<(String, i8), (u32, f64, f64)> = BTreeMap::new();
        for (sh, s) in syns.iter().filter(|(_, s)| s.array == ArrayKind::Static) {
            let level = q.levels.get(sh.index()).copied().unwrap_or(0);
            let got = realised(level);
            let (text, err) = match s.weight {
                Weight::Level(l) => (format!("L{l:+}"), 0.0),
                Weight::Real(w) => (signed(w, 3), got - w),
            };
            let e = by_weight.entry((text, level)).or_insert((0, got, err));
            e.0 += 1;
        }
        for ((text, level), (n, got, err)) in &by_weight {
            let _ = writeln!(
                o,
                "  {text} -> level {level:+} ({}, error {}) x{n}",
                signed(*got, 3),
                signed(*err, 3)
            );
        }
        if let Some(r) = reports.get(&h) {
            let _ = writeln!(
                o,
                "  max error: {} abs, {}% rel, {} merged",
                fx(r.max_abs_error, 3),
                fx(100.0 * r.max_rel_error, 2),
                r.merged
            );
        }
        if let Some((_, s)) = syns.iter().find(|(_, s)| s.array == ArrayKind::Plastic) {
            let units = snn_compiler::plastic_units(s.weight, &q.exc)
                .map_or_else(|| "none".into(), |u| fx(u, 3));
            let high = syns
                .iter()
                .filter(|(_, s)| s.plastic_init == Some(snn_compiler::PlasticState::High))
                .count();
            let _ = writeln!(
                o,
                "  plastic: potentiated weight {units} units, {high} of {plastic} start high"
            );
        }
    }
}

/// Every bias of the chip, by name: current, code and who set it.
fn biases(o: &mut String, img: &ChipImage) {
    o.push_str("\nbiases\n");
    let mut bs: Vec<_> = img.biases.iter().collect();
    bs.sort_by_key(|b| b.id);
    for b in bs {
        let _ = writeln!(
            o,
            "  {:<18} {:.3e} A (coarse {} fine {}, {})",
            spec::bias_name(b.id),
            b.current,
            b.code.coarse,
            b.code.fine,
            b.origin.name()
        );
    }
}

/// Reads a profile for ROLLS from its file name and TOML text, with the origin a snapshot's
/// header names it by (diagnostics are byte spans into `text`).
pub fn profile_from_toml(
    name: &str,
    text: &str,
) -> Result<(MismatchProfile, ProfileOrigin), Vec<Diagnostic>> {
    let profile = MismatchProfile::from_toml_for(text, &Rolls::new())?;
    Ok((profile, ProfileOrigin::file(name, text.as_bytes())))
}

/// Parses, checks, compiles and emits `src` for ROLLS and returns its snapshot text, or the
/// first failing stage's diagnostics (byte spans into `src`).
pub fn compile_snapshot(
    src: &str,
    profile: &MismatchProfile,
    origin: &ProfileOrigin,
    strategy: PlaceStrategy,
    seed: u64,
) -> Result<String, Vec<Diagnostic>> {
    let (c, img) = compile_image(src, profile, strategy, seed, String::new())?;
    Ok(snapshot_text(&c, &img, profile, origin))
}

/// The snapshot format version a snapshot text declares, if it has the snapshot's header.
pub fn format_of(text: &str) -> Option<u32> {
    let mut lines = text.lines();
    if lines.next()? != SNAPSHOT_TITLE {
        return None;
    }
    lines.next()?.strip_prefix("format: ")?.trim().parse().ok()
}

/// Whether two snapshot texts describe the same placement: equal apart from the `snn:` version
/// line, which records the compiler that wrote the snapshot but is not itself under test.
pub fn same_snapshot(a: &str, b: &str) -> bool {
    let body = |t: &str| {
        t.lines()
            .filter(|l| !l.starts_with("snn: "))
            .map(str::to_owned)
            .collect::<Vec<_>>()
    };
    body(a) == body(b)
}

/// A snapshot text as keyed items (`population NAME`, `projection "NAME"`, `bias NAME`, and a
/// `header KEY` per header line), each with its lines, for a logical diff.
pub fn items(text: &str) -> BTreeMap<String, Vec<String>> {
    let mut out: BTreeMap<String, Vec<String>> = BTreeMap::new();
    let mut current: Option<String> = None;
    let mut in_header = true;
    for line in text.lines() {
        if line.is_empty() {
            in_header = false;
            current = None;
            continue;
        }
        if in_header {
            if let Some((k, v)) = line.split_once(": ") {
                out.insert(format!("header {k}"), vec![v.to_owned()]);
            }
            continue;
        }
        if let Some(rest) = line.strip_prefix("  ")
            && let Some(key) = &current
        {
            if key == "biases" {
                let name = rest.split_whitespace().next().unwrap_or("").to_owned();
                let value = rest[name.len()..].trim().to_owned();
                out.insert(format!("bias {name}"), vec![value]);
            } else if let Some(v) = out.get_mut(key) {
                v.push(rest.to_owned());
            }
            continue;
        }
        let key = item_key(line);
        let mut unique = key.clone();
        let mut k = 2;
        while out.contains_key(&unique) {
            unique = format!("{key} #{k}");
            k += 1;
        }
        if unique != "biases" {
            out.insert(unique.clone(), vec![line.to_owned()]);
        }
        current = Some(unique);
    }
    out
}

/// The key of an item's first line: `population NAME` or `projection "NAME"`.
fn item_key(line: &str) -> String {
    if let Some(rest) = line.strip_prefix("projection \"")
        && let Some(end) = rest.rfind("\":")
    {
        return format!("projection \"{}\"", &rest[..end]);
    }
    let mut words = line.split_whitespace();
    match (words.next(), words.next()) {
        (Some(kind), Some(name)) => format!("{kind} {name}"),
        (Some(kind), None) => kind.to_owned(),
        _ => line.to_owned(),
    }
}

/// The label of an item's line: the text before `: `, else its first word (a weight).
fn label(line: &str) -> &str {
    line.split_once(": ")
        .map_or_else(|| line.split(' ').next().unwrap_or(line), |(l, _)| l)
}

/// Whether a population's `neurons:` line differs.
fn moved(a: &[String], b: &[String]) -> bool {
    let neurons = |v: &[String]| v.iter().find(|l| l.starts_with("neurons: ")).cloned();
    neurons(a) != neurons(b)
}

/// The lines of an item that differ: `OLD => NEW` for a line of the same label in both,
/// `- OLD` and `+ NEW` for the others.
fn changed_lines(a: &[String], b: &[String]) -> Vec<String> {
    if let ([x], [y]) = (a, b) {
        return vec![format!("{x} => {y}")];
    }
    let mut out = Vec::new();
    for x in a.iter().filter(|x| !b.contains(x)) {
        match b.iter().find(|y| !a.contains(y) && label(y) == label(x)) {
            Some(y) => out.push(format!("{x} => {y}")),
            None => out.push(format!("- {x}")),
        }
    }
    for y in b.iter().filter(|y| !a.contains(y)) {
        if !a.iter().any(|x| !b.contains(x) && label(x) == label(y)) {
            out.push(format!("+ {y}"));
        }
    }
    out
}

/// What changed from snapshot text `a` to `b` in logical terms, one line per item, sorted by
/// key: `moved population fb: neurons: 0-3 => neurons: 4-7`, `added projection "x": ...`,
/// `removed bias X: ...`. Empty if they describe the same placement.
pub fn diff(a: &str, b: &str) -> Vec<String> {
    let (ia, ib) = (items(a), items(b));
    let mut out = Vec::new();
    for (k, va) in &ia {
        match ib.get(k) {
            None => out.push(format!("removed {k}: {}", va.join("; "))),
            Some(vb) if vb != va && k != "header snn" => {
                let verb = if k.starts_with("population ") && moved(va, vb) {
                    "moved"
                } else {
                    "changed"
                };
                out.push(format!("{verb} {k}: {}", changed_lines(va, vb).join("; ")));
            }
            Some(_) => {}
        }
    }
    for (k, vb) in &ib {
        if !ia.contains_key(k) {
            out.push(format!("added {k}: {}", vb.join("; ")));
        }
    }
    out.sort_by(|x, y| {
        let key = |s: &str| {
            s.split_once(' ')
                .map_or(String::new(), |(_, r)| r.to_owned())
        };
        key(x).cmp(&key(y))
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(src: &str) -> String {
        let profile = MismatchProfile::synthetic("t", 256, 100.0, 0.2, 2, 2, 7);
        compile_snapshot(
            src,
            &profile,
            &ProfileOrigin::file("t.toml", b"x"),
            PlaceStrategy::Mismatch,
            0,
        )
        .unwrap_or_else(|e| panic!("{e:?}"))
    }

    const PROGRAM: &str = "pop a[4] {\n    tonic 120 Hz;\n}\npop b[4];\n\
        connect a -> b one_to_one +0.8;\n";

    fn assert_any(changes: &[String], prefix: &str) {
        assert!(
            changes.iter().any(|c| c.starts_with(prefix)),
            "no `{prefix}` in {changes:?}"
        );
    }

    #[test]
    fn ranges_compress_runs() {
        assert_eq!(ranges(&[0, 1, 2, 3, 40, 42, 43, 44]), "0-3, 40, 42-44");
        assert_eq!(ranges(&[]), "");
        assert_eq!(ranges(&[7]), "7");
    }

    #[test]
    fn the_header_names_profile_seed_and_strategy() {
        let t = snap(PROGRAM);
        assert!(t.starts_with("snn placement snapshot\nformat: 1\n"), "{t}");
        assert!(t.contains("\nprofile: t.toml (blake3 "), "{t}");
        assert!(t.contains("\nseed: 0\nplacement: mismatch\n"), "{t}");
        assert_eq!(format_of(&t), Some(SNAPSHOT_FORMAT));
    }

    #[test]
    fn a_comment_leaves_it_equal_and_a_weight_changes_its_projection_only() {
        let base = snap(PROGRAM);
        let commented = snap(&format!(
            "// a comment\n{}",
            PROGRAM.replace(";\n", "; // c\n")
        ));
        assert_eq!(base, commented);
        let heavier = snap(&PROGRAM.replace("0.8", "1.6"));
        let changes = diff(&base, &heavier);
        assert!(!changes.is_empty());
        for c in &changes {
            assert!(
                c.starts_with("changed projection") || c.contains("bias"),
                "{c}"
            );
        }
        assert_any(&changes, "changed projection \"a -> b (one_to_one)\": ");
    }

    #[test]
    fn a_size_change_names_the_population() {
        let base = snap(PROGRAM);
        let bigger = snap(&PROGRAM.replace("b[4]", "b[5]").replace("one_to_one", "all"));
        let changes = diff(&base, &bigger);
        assert_any(
            &changes,
            "moved population b: population b [4] => population b [5]",
        );
    }

    #[test]
    fn naive_placement_on_flagged_neurons_says_so() {
        let mut profile = MismatchProfile::ideal("t", 256, 100.0);
        profile.neurons[1].hot = true;
        profile.neurons[2].dead = true;
        let t = compile_snapshot(
            PROGRAM,
            &profile,
            &ProfileOrigin::ideal(),
            PlaceStrategy::Naive,
            0,
        )
        .unwrap();
        assert!(
            t.contains("population a [4]\n  neurons: 0-3\n  profile: 100.000 ± 0.000 Hz (range 0.000 Hz)\n  flagged: 1 hot, 1 dead\n"),
            "{t}"
        );
        assert!(!t.contains("population b [4]\n  neurons: 4-7\n  profile: 100.000 ± 0.000 Hz (range 0.000 Hz)\n  flagged"), "{t}");
    }

    #[test]
    fn floats_have_fixed_decimals_and_no_negative_zero() {
        assert_eq!(fx(-0.0001, 3), "0.000");
        assert_eq!(signed(0.8, 3), "+0.800");
        assert_eq!(signed(-1.25, 3), "-1.250");
    }

    #[test]
    fn only_the_snn_version_line_may_differ() {
        let t = snap(PROGRAM);
        let other = t.replace(&format!("snn: {}", env!("CARGO_PKG_VERSION")), "snn: 9.9.9");
        assert!(same_snapshot(&t, &other));
        assert!(diff(&t, &other).is_empty());
        assert!(!same_snapshot(&t, &t.replace("seed: 0", "seed: 1")));
    }
}
