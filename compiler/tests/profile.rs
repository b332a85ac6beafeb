//! Mismatch profiles: the fixture files are exactly what the generator writes, the canonical
//! text round-trips, and every load error is reported with its location.

mod common;

use common::{render, test_target};
use proptest::prelude::*;
use snn_compiler::profile::MismatchProfile;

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
        let text = p.to_toml();
        let back = MismatchProfile::from_toml(&text).unwrap();
        prop_assert_eq!(&back, &p);
        prop_assert_eq!(back.to_toml(), text);
    }
}
