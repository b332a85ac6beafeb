//! The examples in `examples/*.snn`: every one checks clean and is in canonical formatting;
//! the controller expresses the paper's architecture at N = 5 (under 100 neurons) and stays
//! valid when the resolution constant is changed to 7 or 9.

mod common;

use snn_lang::ast::{Gate, Item, Readout};
use snn_lang::{PopKind, Resolved};

fn examples() -> Vec<(String, String)> {
    let files = common::corpus("examples");
    assert!(files.iter().any(|(n, _)| n == "controller"));
    files
}

fn resolve(name: &str, src: &str) -> Resolved {
    let file = snn_lang::parse(src)
        .unwrap_or_else(|d| panic!("{name}:\n{}", common::render(name, src, &d)));
    snn_lang::resolve(&file)
        .unwrap_or_else(|d| panic!("{name}:\n{}", common::render(name, src, &d)))
}

#[test]
fn every_example_checks_clean_and_is_canonical() {
    for (name, src) in examples() {
        resolve(&name, &src);
        let formatted = snn_lang::format_source(&src).unwrap();
        assert_eq!(
            formatted, src,
            "{name}.snn is not in canonical formatting (run `snn fmt`)"
        );
    }
}

#[test]
fn controller_has_the_papers_populations_and_fewer_than_100_neurons() {
    let src = common::read("examples/controller.snn");
    let res = resolve("controller", &src);
    let size = |n: &str| {
        res.pop(n)
            .map(|(_, p)| p.size)
            .unwrap_or_else(|| panic!("no population {n}"))
    };
    // 5 + 5 + 25 + 5 + 4 + 20 + 4 + 4 + 5 + 5 + 12 + 5
    let expected = [
        ("goal", 5),
        ("feedback", 5),
        ("delta", 25),
        ("dplus", 5),
        ("dminus", 4),
        ("transform", 20),
        ("rplus", 4),
        ("rminus", 4),
        ("ms", 5),
        ("ms_inv", 5),
        ("mr", 12),
        ("learn", 5),
    ];
    for (n, s) in expected {
        assert_eq!(size(n), s, "{n}");
    }
    let Some((_, ms)) = res.pop("ms") else {
        unreachable!()
    };
    // The command WTA is a plain population with direct lateral inhibition (no pool neuron).
    assert_eq!(ms.kind, PopKind::Plain);
    assert_eq!(res.neuron_count(), 99);
    assert!(res.neuron_count() < 100);
}

#[test]
fn controller_constructs_and_ast() {
    let src = common::read("examples/controller.snn");
    let file = snn_lang::parse(&src).unwrap();
    let mut kinds = std::collections::BTreeMap::<&str, usize>::new();
    for item in &file.items {
        let k = match item {
            Item::Relation(r) => {
                let general = r
                    .readouts
                    .iter()
                    .any(|o| matches!(o, Readout::General { .. }));
                if general {
                    "relation (general read-out)"
                } else {
                    "relation (preset read-out)"
                }
            }
            Item::Plastic(p) => {
                assert!(
                    matches!(p.gate, Some(Gate::Silent { .. })),
                    "learning gated by silence of D+[1..], D-"
                );
                "plastic"
            }
            Item::Command(c) if c.size.is_some() => "indexed command",
            Item::Command(_) => "switch command",
            Item::Const(_) => "const",
            Item::Params(_) => "params",
            Item::Pop(_) => "pop",
            Item::Wta(_) => "wta",
            Item::Connect(_) => "connect",
            Item::Sensor(_) => "sensor",
            Item::Motor(_) => "motor",
        };
        *kinds.entry(k).or_default() += 1;
    }
    let text: Vec<String> = kinds.iter().map(|(k, n)| format!("{k}: {n}")).collect();
    insta::with_settings!({ snapshot_path => "snapshots", prepend_module_to_snapshot => false }, {
        insta::assert_snapshot!("controller_constructs", text.join("\n"));
        insta::assert_snapshot!("controller_ast", file.dump());
    });
}

#[test]
fn controller_scales_with_the_resolution_constant() {
    let src = common::read("examples/controller.snn");
    assert!(src.contains("const N = 5;"));
    for (n, neurons) in [(7usize, 167usize), (9, 251)] {
        let scaled = src.replace("const N = 5;", &format!("const N = {n};"));
        let res = resolve(&format!("controller at N = {n}"), &scaled);
        assert_eq!(res.pop("dminus").map(|(_, p)| p.size), Some(n - 1));
        assert_eq!(res.pop("transform").map(|(_, p)| p.size), Some(n * (n - 1)));
        // N^2 + N (N - 1) in the arrays + 11 N - 1 one-dimensional neurons (R+ and R- have
        // N - 1 members each, Mr 2 N + 2).
        assert_eq!(res.pop("rplus").map(|(_, p)| p.size), Some(n - 1));
        assert_eq!(res.pop("mr").map(|(_, p)| p.size), Some(2 * n + 2));
        assert_eq!(res.neuron_count(), 2 * n * n + 10 * n - 1);
        assert_eq!(res.neuron_count(), neurons);
    }
}
