//! Quantisation: level weights pass through with default currents, representable real weights
//! are realised exactly, merging is reported, out-of-range weights are located errors, and the
//! fitted currents are never worse than the defaults.

mod common;

use common::{Src, render, test_target};
use proptest::prelude::*;
use snn_compiler::{
    Network, PopRole, ProjectionKind, Quantized, ROUNDING_WARN_REL, Shape, Weight, quantise,
    rounding_warnings, validate,
};

/// One projection per weight list, each weight on its own (pre, post) pair.
fn network(weights: &[&[Weight]], src: &mut Src) -> Network {
    let total: usize = weights.iter().map(|w| w.len()).sum();
    let mut net = Network::new();
    let a = net.add_population(
        "a",
        Shape::D1(total as u32),
        src.line("pop a;"),
        PopRole::Regular,
    );
    let b = net.add_population("b", Shape::D1(1), src.line("pop b[1];"), PopRole::Regular);
    let mut i = 0;
    for (j, ws) in weights.iter().enumerate() {
        let proj = net.add_projection(
            format!("a -> b #{j}"),
            src.line(&format!("a -> b: #{j};")),
            ProjectionKind::Pattern,
        );
        for &w in *ws {
            let pre = net.neuron(a, i).unwrap();
            net.connect(pre, net.neuron(b, 0).unwrap(), w, proj);
            i += 1;
        }
    }
    net
}

fn q(net: &Network) -> Result<Quantized, Vec<snn_lang::Diagnostic>> {
    let t = test_target(4096);
    let info = validate(net, &t).unwrap();
    quantise(net, &info, &t)
}

#[test]
fn levels_pass_through_with_default_currents() {
    let ws: Vec<Weight> = [1, 2, 3, 4, -1, -4].map(Weight::Level).to_vec();
    let net = network(&[&ws], &mut Src::default());
    let r = q(&net).unwrap();
    assert_eq!(r.levels, [1, 2, 3, 4, -1, -4]);
    assert_eq!(r.exc.levels(), [1.0, 2.0, 3.0, 4.0]);
    assert_eq!(r.inh.levels(), [1.0, 2.0, 3.0, 4.0]);
    assert_eq!(r.reports[0].max_abs_error, 0.0);
    assert_eq!(r.reports[0].levels_used, [-4, -1, 1, 2, 3, 4]);
}

#[test]
fn representable_reals_are_exact() {
    // 0.5, 1.0, 1.5, 2.0 = base 0.5 + {0, 0.5, 1.0, 1.5}; inhibitory 2 and 6 = base 2, w = 4.
    let exc: Vec<Weight> = [0.5, 1.0, 1.5, 2.0, 1.0].map(Weight::Real).to_vec();
    let inh: Vec<Weight> = [-2.0, -6.0].map(Weight::Real).to_vec();
    let net = network(&[&exc, &inh], &mut Src::default());
    let r = q(&net).unwrap();
    for (got, want) in r.exc.levels().iter().zip([0.5, 1.0, 1.5, 2.0]) {
        assert!((got - want).abs() < 1e-4, "{:?}", r.exc.levels());
    }
    assert_eq!(&r.levels[..5], [1, 2, 3, 4, 2]);
    assert!(
        r.reports
            .iter()
            .all(|p| p.max_abs_error < 1e-4 && p.merged == 0),
        "{:?}",
        r.reports
    );
    let inh_levels = r.inh.levels();
    let used: Vec<f64> = r.levels[5..]
        .iter()
        .map(|&l| inh_levels[(-l - 1) as usize])
        .collect();
    assert!(
        (used[0] - 2.0).abs() < 1e-4 && (used[1] - 6.0).abs() < 1e-4,
        "{used:?}"
    );
}

#[test]
fn five_distinct_weights_merge_two() {
    let exc: Vec<Weight> = [1.0, 2.0, 3.0, 4.0, 4.1].map(Weight::Real).to_vec();
    let net = network(&[&exc], &mut Src::default());
    let r = q(&net).unwrap();
    let rep = &r.reports[0];
    assert_eq!(rep.merged, 2, "{rep:?}");
    assert_eq!(rep.levels_used.len(), 4);
    assert!(
        rep.max_abs_error < 0.1 && rep.max_rel_error < 0.05,
        "{rep:?}"
    );
}

#[test]
fn out_of_range_weights_are_errors_never_clipped() {
    let mut src = Src::default();
    let ok: Vec<Weight> = vec![Weight::Real(1.0)];
    let big: Vec<Weight> = [9.0, 12.0].map(Weight::Real).to_vec();
    let neg: Vec<Weight> = vec![Weight::Real(-8.5)];
    let net = network(&[&ok, &big, &neg], &mut src);
    insta::assert_snapshot!(render(&q(&net).unwrap_err(), &src.text));
}

#[test]
fn weights_rounded_more_than_a_quarter_warn_at_their_projection() {
    let mut src = Src::default();
    // Many level weights hold the currents near the defaults 1, 2, 3, 4 (±; the fit moves
    // them by about 0.1 towards the reals), so the reals below round by known amounts.
    let levels: Vec<Weight> = (0..40)
        .map(|i| Weight::Level([1, 2, 3, 4, -1, -2, -3, -4][i % 8]))
        .collect();
    let small = vec![Weight::Real(0.3)]; // -> +1 (0.90): 200 % off
    let between = vec![Weight::Real(2.5)]; // -> +2 or +3: about 20 %, no warning
    let close = vec![Weight::Real(3.2)]; // -> +3: about 8 %, no warning
    let inh = [-0.2, -0.25, -1.1].map(Weight::Real).to_vec(); // -> -1 (-0.85): 325 %, 240 %, 23 %
    let net = network(&[&levels, &small, &between, &close, &inh], &mut src);
    let r = q(&net).unwrap();
    let w = rounding_warnings(&net, &r, ROUNDING_WARN_REL);
    assert_eq!(w.len(), 2, "{w:?}");
    assert!(w.iter().all(|d| !d.is_error() && d.code == "W1032"));
    insta::assert_snapshot!(render(&w, &src.text));
    // Levels never warn, even at threshold 0: a level is the program's own choice.
    let only_levels = network(&[&levels], &mut Src::default());
    let rl = q(&only_levels).unwrap();
    assert!(rounding_warnings(&only_levels, &rl, 0.0).is_empty());
}

fn sq_err(ws: &[f64], currents: &[f64]) -> f64 {
    ws.iter()
        .map(|w| {
            currents
                .iter()
                .map(|c| (c - w).powi(2))
                .fold(f64::INFINITY, f64::min)
        })
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn fitted_currents_never_worse_than_defaults(ws in prop::collection::vec(0.05f64..4.0, 1..12)) {
        let weights: Vec<Weight> = ws.iter().map(|&w| Weight::Real(w)).collect();
        let net = network(&[&weights], &mut Src::default());
        let r = q(&net).unwrap();
        let cur = r.exc.levels();
        prop_assert!(r.exc.base >= 0.0 && r.exc.branches.iter().all(|&w| w >= 0.0));
        prop_assert!(cur[3] <= 8.0 + 1e-9);
        prop_assert!(sq_err(&ws, &cur) <= sq_err(&ws, &[1.0, 2.0, 3.0, 4.0]) + 1e-6);
        // Each synapse uses its nearest level.
        for (w, &l) in ws.iter().zip(&r.levels) {
            let mine = (cur[(l - 1) as usize] - w).abs();
            prop_assert!(cur.iter().all(|c| (c - w).abs() >= mine - 1e-12));
        }
    }

    #[test]
    fn a_projection_warns_exactly_when_its_report_is_over_the_threshold(
        groups in prop::collection::vec(prop::collection::vec(-4.0f64..4.0, 1..4), 1..6),
        threshold in 0.0f64..0.6,
    ) {
        let groups: Vec<Vec<Weight>> = groups
            .iter()
            .map(|g| g.iter().map(|&w| Weight::Real(if w.abs() < 0.05 { 0.05 } else { w })).collect())
            .collect();
        let refs: Vec<&[Weight]> = groups.iter().map(Vec::as_slice).collect();
        let mut src = Src::default();
        let net = network(&refs, &mut src);
        let r = q(&net).unwrap();
        let warned: Vec<snn_lang::Span> = rounding_warnings(&net, &r, threshold)
            .iter()
            .map(|d| d.primary.span)
            .collect();
        let expected: Vec<snn_lang::Span> = r
            .reports
            .iter()
            .filter(|p| p.max_rel_error > threshold)
            .map(|p| net.projections[p.projection].span)
            .collect();
        prop_assert_eq!(warned, expected);
    }
}
