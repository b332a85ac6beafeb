//! Mismatch profiles: the fixture files are exactly what the generator writes, the canonical
//! text round-trips, and every load error is reported with its location.

mod common;

use common::{render, test_target};
use proptest::prelude::*;
use snn_compiler::MismatchProfile;

const FIXTURES: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/fixtures/profiles");

/// The committed fixtures and how they are generated. Regenerate with
/// `SNN_BLESS_FIXTURES=1 cargo test -p snn-compiler --test profile`.
fn fixtures() -> Vec<(&'static str, MismatchProfile)> {
    vec![
        ("ideal.toml", MismatchProfile::ideal("ideal-256", 256, 94.7)),
        // The paper: 94.7 ± 11.9 Hz for a 200 Hz input, i.e. σ ≈ 12.6 %.
        (
            "measured-a.toml",
            MismatchProfile::synthetic("synthetic-a", 256, 94.7, 0.126, 3, 2, 1),
        ),
        (
            "measured-b.toml",
            MismatchProfile::synthetic("synthetic-b", 256, 94.7, 0.12, 5, 4, 2),
        ),
    ]
}

#[test]
fn fixture_files_match_the_generator() {
    for (name, profile) in fixtures() {
        let path = format!("{FIXTURES}/{name}");
        let text = profile.to_toml();
        if std::env::var_os("SNN_BLESS_FIXTURES").is_some() {
            std::fs::write(&path, &text).unwrap();
        }
        let on_disk = std::fs::read_to_string(&path).unwrap();
        assert_eq!(on_disk, text, "{name} differs from its generator");
        let loaded = MismatchProfile::from_toml_for(&on_disk, &test_target(256)).unwrap();
        assert_eq!(loaded, profile);
    }
}

#[test]
fn measured_fixtures_look_measured() {
    for (name, p) in fixtures().into_iter().skip(1) {
        let usable: Vec<f64> = p
            .neurons
            .iter()
            .filter(|n| n.usable())
            .map(|n| n.rate_hz)
            .collect();
        let mean = usable.iter().sum::<f64>() / usable.len() as f64;
        let sd =
            (usable.iter().map(|r| (r - mean).powi(2)).sum::<f64>() / usable.len() as f64).sqrt();
        assert!((85.0..105.0).contains(&mean), "{name}: mean {mean}");
        assert!(
            (0.09..0.16).contains(&(sd / mean)),
            "{name}: cv {}",
            sd / mean
        );
        assert!(p.neurons.iter().any(|n| n.hot) && p.neurons.iter().any(|n| n.dead));
        assert!(
            p.neurons
                .iter()
                .filter(|n| n.dead)
                .all(|n| n.rate_hz == 0.0)
        );
    }
}

#[test]
fn load_errors_are_all_reported_with_locations() {
    let src = r#"format = 1
chip = "x"
colour = "blue"

neurons = [
  { id = 0, rate_hz = 90.0 },
  { id = 1, rate_hz = nan },
  { id = 1, rate_hz = 91.0 },
  { id = 7, rate_hz = 91.0, hot = "yes", spare = 1 },
]

[protocol]
input_rate_hz = -5.0
synapse = 3
bias_hash = "abc"
neurons = []
"#;
    let d = MismatchProfile::from_toml_for(src, &test_target(4)).unwrap_err();
    insta::assert_snapshot!(render(&d, src));
}

#[test]
fn syntax_errors_and_count_mismatch() {
    let src = "format = 1\nchip = \"x\"\n[protocol\n";
    let d = MismatchProfile::from_toml(src).unwrap_err();
    insta::assert_snapshot!("syntax", render(&d, src));
    let p = MismatchProfile::ideal("small", 3, 90.0).to_toml();
    let d = MismatchProfile::from_toml_for(&p, &test_target(256)).unwrap_err();
    insta::assert_snapshot!("count", render(&d, &p));
    // Without a target the same text loads.
    assert_eq!(MismatchProfile::from_toml(&p).unwrap().neurons.len(), 3);
}

proptest! {
    #[test]
    fn canonical_text_round_trips(seed in any::<u64>(), n in 1u32..300, sigma in 0.0f64..0.5,
                                  hot in 0u32..5, dead in 0u32..5) {
        let p = MismatchProfile::synthetic("chip \"q\"", n, 94.7, sigma, hot, dead, seed);
        // A chip whose usable neurons all read 0 Hz is refused (E1061): rare at n = 1 or 2.
        prop_assume!(p.neurons.iter().all(|n| !n.usable()) || p.neurons.iter().any(|n| n.usable() && n.rate_hz > 0.0));
        let text = p.to_toml();
        let back = MismatchProfile::from_toml(&text).unwrap();
        prop_assert_eq!(&back, &p);
        prop_assert_eq!(back.to_toml(), text);
    }
}

/// Codes and `line:col` of each diagnostic (1-based).
fn places(d: &[snn_lang::Diagnostic], src: &str) -> Vec<(&'static str, usize, usize)> {
    d.iter()
        .map(|d| {
            let (l, c) = snn_lang::line_col(src, d.primary.span.start as usize);
            (d.code, l, c)
        })
        .collect()
}

/// A small valid profile with one protocol line replaced.
fn with_protocol(line: &str, value: &str) -> String {
    let text = MismatchProfile::ideal("x", 4, 90.0).to_toml();
    let key = format!("{line} = ");
    text.lines()
        .map(|l| {
            if l.starts_with(&key) {
                format!("{key}{value}")
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn an_unknown_synapse_is_an_error_at_the_value() {
    let src = with_protocol("synapse", "\"bogus\"");
    let d = MismatchProfile::from_toml_for(&src, &test_target(4)).unwrap_err();
    let line = src.lines().position(|l| l.starts_with("synapse")).unwrap() + 1;
    assert_eq!(places(&d, &src), [("E1060", line, 11)]);
    assert_eq!(
        d[0].message,
        "`synapse` must name the virtual excitatory synapse the test input used \
         (`virtual-exc-0` .. `virtual-exc-3` on TEST), found `bogus`"
    );
    // A row the target does not have; without a target only the form is checked.
    let src = with_protocol("synapse", "\"virtual-exc-4\"");
    assert_eq!(
        places(
            &MismatchProfile::from_toml_for(&src, &test_target(4)).unwrap_err(),
            &src
        ),
        [("E1060", line, 11)]
    );
    assert!(MismatchProfile::from_toml(&src).is_ok());
    for bad in ["\"virtual-inh-0\"", "\"\"", "\"virtual-exc-\""] {
        let src = with_protocol("synapse", bad);
        assert!(MismatchProfile::from_toml(&src).is_err(), "{bad}");
    }
}

#[test]
fn rates_are_bounded_and_not_all_zero() {
    let zero = MismatchProfile::ideal("x", 4, 0.0).to_toml();
    let d = MismatchProfile::from_toml_for(&zero, &test_target(4)).unwrap_err();
    assert_eq!(places(&d, &zero), [("E1061", 4, 11)]);
    // One neuron firing is enough; flagged neurons do not count.
    let mut p = MismatchProfile::ideal("x", 4, 0.0);
    p.neurons[2].rate_hz = 50.0;
    assert!(MismatchProfile::from_toml(&p.to_toml()).is_ok());
    p.neurons[2].hot = true;
    assert_eq!(
        places(
            &MismatchProfile::from_toml(&p.to_toml()).unwrap_err(),
            &p.to_toml()
        ),
        [("E1061", 4, 11)]
    );
    // 1e300 Hz cannot have been measured (above one spike per microsecond).
    let mut p = MismatchProfile::ideal("x", 4, 90.0);
    p.neurons[1].rate_hz = 1e300;
    let text = p.to_toml();
    let d = MismatchProfile::from_toml(&text).unwrap_err();
    assert_eq!(places(&d, &text), [("E1054", 6, 23)]);
    assert_eq!(
        d[0].message,
        "`rate_hz` must be finite, non-negative and at most 1e6 Hz, found 1e300"
    );
    for (key, value, col) in [
        ("input_rate_hz", "1e300", 17),
        ("input_rate_hz", "inf", 17),
        ("duration_s", "1e300", 14),
        ("duration_s", "nan", 14),
    ] {
        let src = with_protocol(key, value);
        let d = MismatchProfile::from_toml(&src).unwrap_err();
        let line = src.lines().position(|l| l.starts_with(key)).unwrap() + 1;
        assert_eq!(places(&d, &src), [("E1054", line, col)], "{key} = {value}");
    }
}

/// Values a mutation puts in place of a real one: non-finite, negative, zero, huge, wrong types,
/// empty and very long strings.
const EXTREMES: &[&str] = &[
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "0.0",
    "1e300",
    "-1e300",
    "99999999999999999999999",
    "9223372036854775807",
    "true",
    "\"\"",
    "[]",
    "{}",
    "\"virtual-exc-9\"",
];

/// The `(pair, value)` byte ranges of every `key = value` in `text`, in top-level lines and
/// inline tables (a value ends at `,` or `}` outside quotes, a comment or the line's end).
fn pairs(text: &str) -> Vec<(std::ops::Range<usize>, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    let mut line_start = 0;
    for line in text.split_inclusive('\n') {
        let mut from = 0;
        while let Some(eq) = line[from..].find(" = ").map(|i| i + from) {
            let key_start = line[..eq]
                .rfind(['{', ','])
                .map_or(0, |i| i + 1)
                .max(line[..eq].len() - line[..eq].trim_start().len());
            let v0 = eq + 3;
            let mut quoted = false;
            let mut end = line.len();
            for (i, c) in line[v0..].char_indices() {
                match c {
                    '"' => quoted = !quoted,
                    ',' | '}' | '#' | '\n' if !quoted => {
                        end = v0 + i;
                        break;
                    }
                    _ => {}
                }
            }
            let end_trim = v0 + line[v0..end].trim_end().len();
            out.push((
                line_start + key_start..line_start + end_trim,
                line_start + v0..line_start + end_trim,
            ));
            from = end.max(v0);
        }
        line_start += line.len();
    }
    out
}

/// Applies one mutation chosen by `(op, at, value)` to `text`.
fn mutate(text: &str, op: u8, at: usize, value: usize) -> String {
    let ps = pairs(text);
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    // Mostly replacements: a duplicated line is nearly always refused.
    match op % 8 {
        0..=6 if !ps.is_empty() => {
            let (pair, val) = ps[at % ps.len()].clone();
            let mut t = text.to_string();
            if op % 8 < 6 {
                // One choice more than the list: a very long string.
                let v = EXTREMES
                    .get(value % (EXTREMES.len() + 1))
                    .map_or_else(|| format!("\"{}\"", "x".repeat(10_000)), |v| v.to_string());
                t.replace_range(val, &v);
            } else {
                // Drop the key (and the separator after it in an inline table).
                let end = if t[pair.end..].starts_with(", ") {
                    pair.end + 2
                } else {
                    pair.end
                };
                t.replace_range(pair.start..end, "");
            }
            t
        }
        _ => {
            // Duplicate a line: a table header gives a duplicate table, a key a duplicate key.
            let i = at % lines.len().max(1);
            let mut t: Vec<&str> = lines.clone();
            if let Some(l) = lines.get(i) {
                t.insert(i, l);
            }
            t.concat()
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 128,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20),
        ..ProptestConfig::default()
    })]

    /// Random mutations of a valid profile never panic; an accepted one is in range.
    #[test]
    fn mutated_profiles_are_refused_or_in_range(
        ops in prop::collection::vec((any::<u8>(), any::<usize>(), any::<usize>()), 1..3),
    ) {
        let mut text = MismatchProfile::synthetic("m", 8, 94.7, 0.126, 1, 1, 3).to_toml();
        for (op, at, value) in ops {
            text = mutate(&text, op, at, value);
        }
        let target = test_target(8);
        if let Ok(p) = MismatchProfile::from_toml_for(&text, &target) {
            prop_assert_eq!(p.neurons.len(), 8);
            for n in &p.neurons {
                prop_assert!(n.rate_hz.is_finite() && (0.0..=1e6).contains(&n.rate_hz), "{text}");
            }
            prop_assert!(p.neurons.iter().any(|n| n.usable() && n.rate_hz > 0.0)
                || p.neurons.iter().all(|n| !n.usable()));
            let pr = &p.protocol;
            prop_assert!(pr.input_rate_hz > 0.0 && pr.input_rate_hz <= 1e6);
            prop_assert!(pr.duration_s > 0.0 && pr.duration_s <= 1e9);
            prop_assert!(["virtual-exc-0", "virtual-exc-1", "virtual-exc-2", "virtual-exc-3"]
                .contains(&pr.synapse.as_str()), "{}", pr.synapse);
            prop_assert_eq!(pr.bias_hash.len(), 64);
        }
    }
}

#[test]
fn the_mutator_finds_every_value() {
    let text = "a = 1\nb = \"x, y\" # c\nn = [\n  { id = 0, rate_hz = 9.5 },\n]\n";
    let vals: Vec<&str> = pairs(text).into_iter().map(|(_, v)| &text[v]).collect();
    assert_eq!(vals, ["1", "\"x, y\"", "[", "0", "9.5"]);
    assert_eq!(
        mutate(text, 6, 3, 0),
        "a = 1\nb = \"x, y\" # c\nn = [\n  {rate_hz = 9.5 },\n]\n"
    );
}
