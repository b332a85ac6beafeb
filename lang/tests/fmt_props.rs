//! Properties of the formatter on generated expressions: printing with minimal parentheses
//! keeps the tree (and therefore the value) of any fully parenthesised expression.

mod common;

use proptest::prelude::*;

/// Fully parenthesised random integer expressions over the constants A and B.
fn expr_text() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        (0i64..20).prop_map(|v| v.to_string()),
        Just("A".to_string()),
        Just("B".to_string())
    ];
    leaf.prop_recursive(6, 64, 3, |inner| {
        prop_oneof![
            (
                inner.clone(),
                prop::sample::select(vec!["+", "-", "*", "/"]),
                inner.clone()
            )
                .prop_map(|(a, op, b)| format!("({a} {op} {b})")),
            inner.clone().prop_map(|a| format!("(-{a})")),
            (
                prop::sample::select(vec!["min", "max"]),
                prop::collection::vec(inner, 1..4)
            )
                .prop_map(|(f, args)| format!("{f}({})", args.join(", "))),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]

    #[test]
    fn minimal_parentheses_keep_the_tree_and_value(e in expr_text()) {
        let src = format!("const A = 7;\nconst B = 3;\nconst X = {e};\n");
        let file = snn_lang::parse(&src).expect("generated expression parses");
        let formatted = snn_lang::format_file(&file, &src);
        let again = snn_lang::parse(&formatted).expect("formatted expression parses");
        prop_assert_eq!(common::without_spans(&again), common::without_spans(&file));
        prop_assert!(formatted.len() <= src.len(), "formatting never adds parentheses");
        let value = |f: &snn_lang::ast::File| snn_lang::analyse(f).0.consts.get("X").copied();
        prop_assert_eq!(value(&again), value(&file));
    }
}

#[test]
fn precedence_examples() {
    let cases = [
        ("(1 + 2) * 3", "(1 + 2) * 3"),
        ("1 + (2 * 3)", "1 + 2 * 3"),
        ("(1 - 2) - 3", "1 - 2 - 3"),
        ("1 - (2 - 3)", "1 - (2 - 3)"),
        ("(8 / 4) / 2", "8 / 4 / 2"),
        ("8 / (4 / 2)", "8 / (4 / 2)"),
        ("-(1 + 2)", "-(1 + 2)"),
        ("(-1) * 2", "-1 * 2"),
        ("max((1), (2 + 3))", "max(1, 2 + 3)"),
    ];
    for (input, want) in cases {
        let src = format!("const X = {input};\n");
        let out = snn_lang::format_source(&src).unwrap();
        assert_eq!(out, format!("const X = {want};\n"), "{input}");
    }
}

#[test]
fn a_trailing_comment_stays_after_the_code_it_follows() {
    let cases = [
        (
            "pop x[3] { leak tau1; } // tail\n",
            "pop x[3] {\n    leak tau1;\n} // tail\n",
        ),
        (
            "params { tau_mem = 20 ms; refractory = 2 ms; } // p\n",
            "params {\n    tau_mem = 20 ms;\n    refractory = 2 ms;\n} // p\n",
        ),
        ("pop a[2]; pop b[2]; // b\n", "pop a[2];\npop b[2]; // b\n"),
        (
            "pop x[3] {\n    leak tau1; // inside\n} // tail\n",
            "pop x[3] {\n    leak tau1; // inside\n} // tail\n",
        ),
    ];
    for (input, want) in cases {
        let out = snn_lang::format_source(input).unwrap();
        assert_eq!(out, want, "{input}");
        assert_eq!(
            snn_lang::format_source(&out).unwrap(),
            out,
            "idempotent: {input}"
        );
    }
}
