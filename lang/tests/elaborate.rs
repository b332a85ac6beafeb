//! The elaboration helpers the lowering uses (`Resolved::pattern_pairs`, `map_pairs`,
//! `readout_synapses`), against hand-derived connectivity.

mod common;

use snn_lang::ReadoutSynapse;
use snn_lang::ast::{Item, RelInput, RelationDecl};

fn relation<'a>(file: &'a snn_lang::ast::File, name: &str) -> &'a RelationDecl {
    file.items
        .iter()
        .find_map(|i| match i {
            Item::Relation(r) if r.name.name == name => Some(r),
            _ => None,
        })
        .unwrap_or_else(|| panic!("no relation {name}"))
}

/// The synapses of the first readout of relation `name` (3 x 3) in source `src`.
fn first_readout_3x3(src: &str, name: &str) -> Vec<ReadoutSynapse> {
    let file = snn_lang::parse(src).unwrap();
    let res = snn_lang::resolve(&file).unwrap();
    res.readout_synapses(&relation(&file, name).readouts[0], 3, 3)
        .unwrap()
}

fn syn(out: &str, from: usize, to: usize) -> ReadoutSynapse {
    ReadoutSynapse {
        out: out.into(),
        from,
        to,
    }
}

#[test]
fn difference_preset_wires_the_diagonals() {
    let src = "pop x[3];\npop y[3];\nrelation d[3, 3] {\n    rows x +3;\n    release y -4;\n    readout difference -> p[3], m[2] +3;\n}\n";
    let got = first_readout_3x3(src, "d");
    // Row i (x), column j (y), neuron 3i + j: p[j - i] for j >= i, m[i - j - 1] for i > j.
    let want = vec![
        syn("p", 0, 0),
        syn("p", 1, 1),
        syn("p", 2, 2),
        syn("m", 3, 0),
        syn("p", 4, 0),
        syn("p", 5, 1),
        syn("m", 6, 1),
        syn("m", 7, 0),
        syn("p", 8, 0),
    ];
    assert_eq!(got, want);
}

#[test]
fn sum_preset_saturates_and_clamps() {
    let src = "pop x[3];\npop y[3];\nrelation s[3, 3] {\n    rows x +2;\n    cols y +2;\n    readout sum -> p[3], m[3] +3;\n}\n";
    let got = first_readout_3x3(src, "s");
    assert_eq!(got.len(), 18);
    // Neuron (1, 2) = 5: p[min(3, 2)] = p[2], m[max(1, 0)] = m[1]. Neuron (2, 0) = 6: p[2], m[0].
    assert!(got.contains(&syn("p", 5, 2)) && got.contains(&syn("m", 5, 1)));
    assert!(got.contains(&syn("p", 6, 2)) && got.contains(&syn("m", 6, 0)));
}

#[test]
fn controller_transformation_and_rate_code() {
    let src = common::read("examples/controller.snn");
    let file = snn_lang::parse(&src).unwrap();
    let res = snn_lang::resolve(&file).unwrap();
    let t = relation(&file, "transform");
    // Row i is the error d = i + 1 (no row for d = 0). rplus[k] raises the command to k + 1 and
    // rminus[k] lowers it to k: rplus[min(m + d, 4) - 1] from every column but the top one,
    // rminus[max(m - d, 0)] from every column but the bottom one (a command at the clamp has
    // nowhere to go): 4 x 4 outputs each.
    let plus = res.readout_synapses(&t.readouts[0], 4, 5).unwrap();
    let minus = res.readout_synapses(&t.readouts[1], 4, 5).unwrap();
    assert_eq!(plus.len(), 16);
    assert_eq!(minus.len(), 16);
    // T(d = 1, m = 2) = neuron 2 -> raise to 3 (rplus[2]), lower to 1 (rminus[1]);
    // T(d = 3, m = 3) = 2 * 5 + 3 -> raise to the clamp 4 (rplus[3]); T(d = 3, m = 4) lowers to
    // rminus[1] and does not raise.
    assert!(plus.contains(&syn("rplus", 2, 2)) && minus.contains(&syn("rminus", 2, 1)));
    assert!(plus.contains(&syn("rplus", 2 * 5 + 3, 3)));
    assert!(!plus.iter().any(|s| s.from == 2 * 5 + 4));
    assert!(minus.contains(&syn("rminus", 2 * 5 + 4, 1)));
    assert!(minus.contains(&syn("rminus", 3 * 5 + 1, 0)));
    assert!(!minus.iter().any(|s| *s == syn("rminus", 3 * 5, 0)));
    // dplus[1..] and dminus both drive rows 0..4 one to one (no map).
    let rows_dminus: &RelInput = &t.inputs[1];
    assert!(rows_dminus.map.is_none());
    // ms[m] -> mr[0..=2m+1] (two rate neurons per level): 2 + 4 + 6 + 8 + 10 synapses.
    let connect = file
        .items
        .iter()
        .find_map(|i| match i {
            Item::Connect(c) if c.source.name.name == "ms" && c.target.name.name == "mr" => Some(c),
            _ => None,
        })
        .unwrap();
    let pairs = res.pattern_pairs(&connect.pattern, 5, 12, "mr").unwrap();
    assert_eq!(pairs.len(), 30);
    assert!(pairs.contains(&(4, 0)) && pairs.contains(&(4, 9)) && !pairs.contains(&(4, 10)));
    assert!(pairs.contains(&(0, 1)) && !pairs.contains(&(0, 2)));
}

#[test]
fn explicit_pairs_and_one_to_one() {
    let src = "pop a[4];\npop b[4];\nconnect a -> b pairs(0 -> 1, 2 -> 3, 3 -> 0..2) +2;\nconnect a -> b one_to_one +1;\n";
    let file = snn_lang::parse(src).unwrap();
    let res = snn_lang::resolve(&file).unwrap();
    let pats: Vec<_> = file
        .items
        .iter()
        .filter_map(|i| match i {
            Item::Connect(c) => Some(&c.pattern),
            _ => None,
        })
        .collect();
    assert_eq!(
        res.pattern_pairs(pats[0], 4, 4, "b").unwrap(),
        vec![(0, 1), (2, 3), (3, 0), (3, 1)]
    );
    assert_eq!(
        res.pattern_pairs(pats[1], 4, 4, "b").unwrap(),
        vec![(0, 0), (1, 1), (2, 2), (3, 3)]
    );
    assert_eq!(
        res.pattern_pairs(pats[1], 4, 3, "b").unwrap_err().code,
        "E0320"
    );
}

#[test]
fn absurd_sizes_neither_overflow_nor_stall_the_checker() {
    // A 2^32 x 2^32 array (its size saturates instead of overflowing), a read-out over it that
    // would take 2^64 steps to walk (skipped beyond `MAX_ELABORATION`), and sizes whose sum
    // overflows 64 bits: the checker returns at once; the compiler refuses the file (E1106).
    let src = "pop s[3];\nrelation x[4294967296, 4294967296] {\n    rows s map(k -> k) +1;\n    cols s map(k -> k) +1;\n    out o[2] = [0] +1 when i == j;\n}\npop b[9223372036854775807];\npop c[9223372036854775807];\n";
    let file = snn_lang::parse(src).unwrap();
    let res = snn_lang::resolve(&file).unwrap();
    assert_eq!(res.neuron_count(), usize::MAX);
    assert_eq!(res.pop("x").map(|(_, p)| p.size), Some(usize::MAX));
}
