//! Every compiler error that a `.snn` file can trigger, reached from source through
//! `compile` and rendered with its location (one snapshot per case). Some need a target other
//! than the ROLLS-like one (no plastic array, a fan-in limit, one shared leak, a low level-current
//! ceiling); the case says which.

mod common;

use common::{render, test_target};
use snn_compiler::{MismatchProfile, PlaceConfig, PlaceStrategy, TargetSpec, compile};

fn errors(src: &str, tweak: fn(&mut TargetSpec)) -> String {
    let file = snn_lang::parse(src).unwrap_or_else(|d| panic!("{}", render(&d, src)));
    let mut t = test_target(256);
    tweak(&mut t);
    let profile = MismatchProfile::synthetic("chip-e", 256, 94.7, 0.12, 3, 3, 11);
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Mismatch,
    };
    match compile(&file, &t, &profile, &cfg) {
        Ok(_) => "compiled without errors".into(),
        Err(d) => render(&d, src),
    }
}

fn rolls(_: &mut TargetSpec) {}

#[test]
fn too_many_neurons() {
    let src = "const N = 12;\npop a[N];\npop b[N];\nrelation big[N, N] {\n    rows a +3;\n    cols b +2;\n}\npop c[100];\n";
    insta::assert_snapshot!(errors(src, rolls));
}

#[test]
fn pair_twice_with_different_weights_and_signs() {
    let src = "pop a[2];\npop b[2];\nconnect a -> b all +2;\nconnect a -> b one_to_one +3;\nconnect a -> b pairs(0 -> 1) -1;\n";
    insta::assert_snapshot!(errors(src, rolls));
}

#[test]
fn too_many_input_streams() {
    let src = "pop g[2] {\n    tonic 100 Hz;\n}\ncommand c1: excite g at 200 Hz;\ncommand c2: excite g at 300 Hz;\ncommand c3: excite g at 400 Hz;\ncommand c4: excite g[1] at 500 Hz;\n";
    insta::assert_snapshot!(errors(src, rolls));
}

#[test]
fn plastic_without_plastic_array() {
    let src = "pop l[2];\npop m[2];\nplastic l -> m all gate always;\n";
    insta::assert_snapshot!(errors(src, |t| t.plastic_array = None));
}

#[test]
fn fan_in_limit() {
    let src = "pop a[4];\npop b[2];\nconnect a -> b all +1;\n";
    insta::assert_snapshot!(errors(src, |t| t.static_array.max_fan_in = Some(3)));
}

#[test]
fn pins_out_of_range_and_overlapping() {
    let src = "pop a[5] {\n    at 0..5;\n}\npop b[5] {\n    at 3..8;\n}\npop c[4] {\n    at 254..258;\n}\n";
    insta::assert_snapshot!(errors(src, rolls));
}

#[test]
fn leak_select_without_per_neuron_tau() {
    let src = "pop a[2] {\n    leak tau1;\n}\n";
    insta::assert_snapshot!(errors(src, |t| t.per_neuron_tau_select = false));
}

#[test]
fn level_beyond_a_smaller_target() {
    let src = "pop a[2];\npop b[2];\nconnect a -> b all +4;\nconnect b -> a all -3;\n";
    insta::assert_snapshot!(errors(src, |t| {
        t.exc_levels = 2;
        t.inh_levels = 2;
    }));
}

#[test]
fn real_weight_beyond_largest_level_current() {
    let src = "pop a[2];\npop b[2];\nconnect a -> b all +3.75;\nconnect b -> a one_to_one +1.5;\n";
    insta::assert_snapshot!(errors(src, |t| t.max_level_current = 3.0));
}

#[test]
fn pin_on_a_hot_neuron() {
    let profile = MismatchProfile::synthetic("chip-e", 256, 94.7, 0.12, 3, 3, 11);
    let hot = profile.neurons.iter().position(|n| n.hot).unwrap();
    let src = format!("pop a[2] {{\n    at {hot}..{};\n}}\n", hot + 2);
    insta::assert_snapshot!(errors(&src, rolls));
}

#[test]
fn the_controller_compiles_on_every_fixture() {
    let src = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../examples/controller.snn"
    ))
    .unwrap();
    assert_eq!(errors(&src, rolls), "compiled without errors");
}

#[test]
fn requested_virtual_rows() {
    let src = "pop f[2] {\n    tonic 50 Hz;\n}\nsensor s1: gyro bins(2, 0 .. 10) -> f at 800 Hz row 1;\nsensor s2: accel bins(2, 0 .. 10) -> f at 700 Hz row 1;\nsensor s3: light bins(2, 0 .. 10) -> f at 600 Hz row 7;\n";
    insta::assert_snapshot!(errors(src, rolls));
    // Honoured when valid: the sensor keeps row 2, the tonic drive takes the lowest free row.
    let ok = "pop f[2] {\n    tonic 50 Hz;\n}\nsensor s1: gyro bins(2, 0 .. 10) -> f at 800 Hz row 0;\nsensor s2: accel bins(2, 0 .. 10) -> f at 700 Hz row 2;\n";
    let file = snn_lang::parse(ok).unwrap();
    let net = snn_compiler::lower(&file).unwrap();
    let info = snn_compiler::validate(&net, &test_target(256)).unwrap();
    // Routes: tonic f[0], tonic f[1], s1 bin0, s1 bin1, s2 bin0, s2 bin1.
    assert_eq!(info.input_rows, [1, 1, 0, 0, 2, 2]);
}

#[test]
fn networks_too_large_to_lower_are_refused_before_allocation() {
    // Sizes that would exhaust memory (and overflow a saturating-free neuron count) are one
    // located error, not an allocation: E1106 at the largest population.
    let huge = "pop a[3];\nwta w[3] {\n    pool 5000000000;\n}\npop b[9223372036854775807];\npop c[9223372036854775807];\npop d[9223372036854775807];\n";
    insta::assert_snapshot!(errors(huge, rolls));
    // Within the neuron limit but a cross product beyond the synapse budget: E1107, once.
    let dense = "pop a[5000];\npop b[5000];\nconnect a -> b all +1;\nconnect b -> a all +1;\n";
    insta::assert_snapshot!(errors(dense, rolls));
    // The limits leave room for every real target: 4096 x 4096 `all` is within budget.
    let file = snn_lang::parse("pop a[4096];\npop b[4096];\nconnect a -> b all +1;\n").unwrap();
    let net = snn_compiler::lower(&file).unwrap();
    assert_eq!(net.synapses.len(), 4096 * 4096);
}
