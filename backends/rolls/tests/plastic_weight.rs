//! The weight on a `plastic` line sets the potentiated current `PA_WHIDN_N`, in the unit
//! weights of static synapses; two different plastic weights are E2010; a written weight and a
//! `PA_WHIDN_N` param together are E2012 at both places; without a written weight the param
//! (or the default weight +1) sets it.

use snn_compiler::{MismatchProfile, PlaceConfig, PlaceStrategy};
use snn_lang::Span;
use snn_rolls::Rolls;
use snn_rolls::bias::{self, id};
use snn_rolls::{BiasOrigin, BiasSetting, ChipImage};
use snn_rolls::{EmitMeta, WEIGHT_UNIT_CURRENT, emit};

/// (code, span, secondary spans) of each error.
type Errors = Vec<(String, Span, Vec<Span>)>;

fn build(src: &str) -> Result<ChipImage, Errors> {
    let to_errs = |e: Vec<snn_lang::Diagnostic>| -> Errors {
        e.into_iter()
            .map(|d| {
                let sec = d.secondary.iter().map(|l| l.span).collect();
                (d.code.to_string(), d.primary.span, sec)
            })
            .collect()
    };
    let file = snn_lang::parse(src).map_err(to_errs)?;
    let cfg = PlaceConfig {
        seed: 0,
        strategy: PlaceStrategy::Naive,
    };
    let prof = MismatchProfile::ideal("ideal", 256, 100.0);
    let c = snn_compiler::compile(&file, &Rolls::new(), &prof, &cfg).map_err(to_errs)?;
    let meta = EmitMeta {
        source: src.into(),
        profile_chip_id: "ideal".into(),
    };
    emit(&c.network, &c.info, &c.placement, &c.quantized, &meta).map_err(to_errs)
}

fn program(params: &str, plastic: &str) -> String {
    format!(
        "params {{ {params} }}\npop a[2];\npop b[2];\npop c[2];\nconnect a -> c one_to_one +3;\n\
         {plastic}\n"
    )
}

fn whidn(img: &ChipImage) -> BiasSetting {
    img.biases[usize::from(id::PA_WHIDN_N)]
}

/// Asserts that `img` has the potentiated current of `units` unit weights of `unit` A.
fn assert_whidn(img: &ChipImage, units: f64, unit: f64, what: &str) {
    let want = BiasSetting::for_current(id::PA_WHIDN_N, units * unit, BiasOrigin::Weights)
        .expect("a codable current");
    let got = whidn(img);
    assert_eq!((got.code, got.origin), (want.code, want.origin), "{what}");
    assert!(
        (got.current - want.current).abs() <= 1e-12 * want.current,
        "{what}: {} A, want {} A",
        got.current,
        want.current
    );
}

fn span_of(src: &str, text: &str) -> Span {
    let at = src
        .find(text)
        .unwrap_or_else(|| panic!("`{text}` in the source"));
    Span::new(at, at + text.len())
}

#[test]
fn the_written_plastic_weight_sets_the_potentiated_current() {
    let line = |w: &str| format!("plastic a -> b one_to_one {w} init high gate always;");
    let mut codes = Vec::new();
    for (w, units) in [("+1", 1.0), ("+4", 4.0), ("+2.5", 2.5), ("", 1.0)] {
        let img = build(&program("", &line(w))).unwrap_or_else(|e| panic!("{w}: {e:?}"));
        assert_whidn(&img, units, WEIGHT_UNIT_CURRENT, &format!("weight {w:?}"));
        codes.push(whidn(&img).code);
    }
    // `+1`, `+4` and `+2.5` give three different codes (the bug: all the default).
    assert!(codes[0] != codes[1] && codes[1] != codes[2] && codes[0] != codes[2]);
    // In the unit weights of static synapses: `weight_unit` scales it too.
    let img = build(&program("weight_unit = 200 nA;", &line("+3.7"))).expect("compiles");
    assert_whidn(&img, 3.7, 200e-9, "+3.7 at 200 nA");
    let code = whidn(&img).code;
    assert_eq!(
        Ok((code.coarse, code.fine)),
        bias::best_code(0.74e-6),
        "the controller's 0.74 uA"
    );
}

/// A level `k` on a plastic line is what level `k` carries on a static synapse of the same
/// program, even where the fitted level currents are not `k` units.
#[test]
fn a_plastic_level_is_the_current_of_that_static_level() {
    let src = "pop a[2];\npop b[2];\npop c[2];\nconnect a -> c one_to_one +0.5;\n\
               connect c -> a one_to_one +1.7;\nplastic a -> b all +2 init low gate always;\n";
    let img = build(src).expect("compiles");
    let file = snn_lang::parse(src).expect("parses");
    let c = snn_compiler::compile(
        &file,
        &Rolls::new(),
        &MismatchProfile::ideal("ideal", 256, 100.0),
        &PlaceConfig {
            seed: 0,
            strategy: PlaceStrategy::Naive,
        },
    )
    .expect("compiles");
    let level2 = c.quantized.exc.levels()[1];
    assert!(
        (level2 - 2.0).abs() > 0.01,
        "the fit moved level 2 ({level2})"
    );
    assert_whidn(&img, level2, WEIGHT_UNIT_CURRENT, "level 2");
}

#[test]
fn two_different_plastic_weights_are_e2010_and_equal_ones_are_not() {
    let two = |w1: &str, w2: &str| {
        program(
            "",
            &format!(
                "plastic a -> b one_to_one {w1} init low gate always;\n\
                 plastic a -> c one_to_one {w2} init low gate always;"
            ),
        )
    };
    let src = two("+1", "+2.0");
    let e = build(&src).expect_err("two weights");
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].0, "E2010");
    assert_eq!(
        e[0].1,
        span_of(&src, "plastic a -> c one_to_one +2.0 init low gate always;")
    );
    // `+2` and `+2.0` are one weight: level 2 carries 2 units at these level currents.
    let img = build(&two("+2", "+2.0")).expect("one weight");
    assert_whidn(&img, 2.0, WEIGHT_UNIT_CURRENT, "+2 and +2.0");
    // A line without a weight has the default +1, which differs from +3.
    assert_eq!(build(&two("", "+3")).expect_err("+1 and +3")[0].0, "E2010");
}

#[test]
fn a_written_weight_and_a_pa_whidn_n_param_are_a_located_error() {
    let src = program(
        "PA_WHIDN_N = 0.17 uA;",
        "plastic a -> b one_to_one +2 init high gate always;",
    );
    let e = build(&src).expect_err("set twice");
    assert_eq!(e.len(), 1, "{e:?}");
    assert_eq!(e[0].0, "E2012");
    assert_eq!(e[0].1, span_of(&src, "PA_WHIDN_N = 0.17 uA;"));
    let plus2 = src.find("+2 init").expect("the weight");
    assert_eq!(e[0].2, [Span::new(plus2, plus2 + 2)]);
}

#[test]
fn without_a_written_weight_the_param_sets_the_current() {
    let src = program(
        "PA_WHIDN_N = 0.17 uA;",
        "plastic a -> b one_to_one init high gate always;",
    );
    let img = build(&src).expect("compiles");
    let want = BiasSetting::for_current(id::PA_WHIDN_N, 0.17e-6, BiasOrigin::Param)
        .expect("a codable current");
    assert_eq!(whidn(&img).code, want.code);
    assert_eq!(whidn(&img).origin, BiasOrigin::Param);
    // Without plastic synapses the param is a plain bias.
    let img = build(&program("PA_WHIDN_N = 0.17 uA;", "")).expect("compiles");
    assert_eq!(whidn(&img).origin, BiasOrigin::Param);
}

#[test]
fn a_plastic_dpi_of_twice_the_gain_halves_the_current() {
    // The default PDPI_THR_P is C U_T / (κ 50 ms) = 1.418 pA; 2.836 pA doubles the gain.
    let src = program(
        "PDPI_THR_P = 2.836 pA;",
        "plastic a -> b one_to_one +4 init high gate always;",
    );
    let img = build(&src).expect("compiles");
    let got = whidn(&img).current;
    let want = 4.0 * WEIGHT_UNIT_CURRENT / 2.0;
    assert!((got - want).abs() < 0.02 * want, "{got} A, about {want} A");
}
