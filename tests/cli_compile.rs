//! `snn compile` warns (W1032, located at the projection, exit 0, output still written) when the
//! quantiser realises a real weight more than 25 % off, and the shipped examples do not warn;
//! it notes a profile measured under other biases than the program's.

mod common;

use common::{assert_contains_all, run, s, snn, write_file};

/// Every example and tutorial file that compiles (the broken tutorial file is for `snn check`).
fn examples() -> Vec<String> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut v = Vec::new();
    for dir in ["examples", "examples/tutorial"] {
        for e in std::fs::read_dir(root.join(dir)).expect("examples") {
            let name = e.expect("entry").file_name().to_string_lossy().into_owned();
            if name.ends_with(".snn") && name != "01_mistakes.snn" {
                v.push(format!("{dir}/{name}"));
            }
        }
    }
    v.sort();
    v
}

#[test]
fn the_examples_compile_without_rounding_warnings() {
    let files = examples();
    assert!(files.len() >= 9, "{files:?}");
    assert!(files.iter().any(|f| f == "examples/controller.snn"));
    for f in &files {
        // The quantisation report shows every projection's error; the warning goes to stderr.
        let (code, out, err) = snn(&["compile", f, "--emit", "quant"]);
        assert_eq!(code, 0, "{f}: {err}");
        assert!(out.starts_with("exc: "), "{f}: {out}");
        // Two examples drive row 0 within the mismatch margin of threshold (a true W1040:
        // docs/rates.md); nothing else warns but the weak gate below.
        let expected = match f.as_str() {
            "examples/adder.snn" => 2,
            "examples/reflex.snn" => 1,
            _ => 0,
        };
        assert_eq!(err.matches("W1040").count(), expected, "{f} warns:\n{err}");
        // The tutorial's gate that is too weak on purpose (a true W1042: docs/tutorial.md).
        let weak_gate = f == "examples/tutorial/04_weak_gate.snn";
        assert_eq!(err.contains("W1042"), weak_gate, "{f} warns:\n{err}");
        if expected == 0 && !weak_gate {
            assert!(err.is_empty(), "{f} warns:\n{err}");
        }
        assert!(!err.contains("W1032"), "{f} warns:\n{err}");
    }
}

#[test]
fn a_weight_far_from_every_level_warns_at_its_projection() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The four levels hold the currents near 1, 2, 3, 4; 0.3 can only go to level +1.
    let src = write_file(
        dir.path().join("far.snn"),
        "pop a[4];\npop b[4];\n\
         connect a -> b one_to_one +1;\n\
         connect a -> b pairs(0 -> 1) +2;\n\
         connect a -> b pairs(0 -> 2) +3;\n\
         connect a -> b pairs(0 -> 3) +4;\n\
         connect b -> a one_to_one +0.3;\n\
         connect b -> a pairs(0 -> 1) +2.9;\n",
    );
    let out = dir.path().join("far.rolls");
    let (code, _, err) = snn(&["compile", s(&src), "-o", s(&out)]);
    assert_eq!(code, 0, "a warning is not an error: {err}");
    assert!(out.is_file(), "the image is still written");
    assert_eq!(
        err.matches("W1032").count(),
        2,
        "one warning (code + note):\n{err}"
    );
    assert_contains_all(
        &err,
        &[
            "far.snn:7:1",
            "weight 0.3 of `b -> a (one_to_one)` is realised as level +1",
            "rounded to level +1",
            "all 4 synapses of this projection are more than 25 % off",
        ],
    );
    // 2.9 is close to level +3: no warning at line 8.
    assert!(!err.contains("far.snn:8:"), "{err}");
    // `snn run` of the source shows the same warning before running.
    let exp = write_file(
        dir.path().join("e.toml"),
        "duration = \"0.1 s\"\nchip_seed = 1\nplant_seed = 1\n",
    );
    let (_, _, err) = run(&src, &exp, &dir.path().join("r"), &[]);
    assert_contains_all(&err, &["far.snn:7:1", "W1032"]);
}

/// A profile measured at the default biases, for a program with other biases, gets a note
/// naming the command that measures the chip at the program's operating point; the profile
/// measured under the program's biases, a naive placement and synthetic profiles get none.
#[test]
fn a_profile_from_another_operating_point_gets_a_note() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = "examples/controller.snn";
    let (default, under) = (dir.path().join("d.toml"), dir.path().join("u.toml"));
    assert_eq!(snn(&["profile", "--chip", "3", "-o", s(&default)]).0, 0);
    let (code, _, err) = snn(&["profile", "--chip", "3", "--biases", src, "-o", s(&under)]);
    assert_eq!(code, 0, "{err}");
    let out = dir.path().join("x.rolls");
    let note = format!("measure the chip with `snn profile --chip 3 --biases {src}`");
    let (code, _, err) = snn(&["compile", src, "--profile", s(&default), "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains(&note), "{err}");
    assert!(out.exists());
    for extra in [
        vec!["--profile", s(&under)],
        vec!["--profile", s(&default), "--placement", "naive"],
        vec!["--profile", "tests/fixtures/profiles/measured-a.toml"],
    ] {
        let mut args = vec!["compile", src, "-o", s(&out)];
        args.extend(extra.iter().copied());
        let (code, _, err) = snn(&args);
        assert_eq!(code, 0, "{err}");
        assert!(!err.contains("note:"), "{args:?}: {err}");
    }
}

#[test]
fn listing_prints_the_aer_words_the_help_offers() {
    let (code, help, _) = snn(&["compile", "--help"]);
    assert_eq!(code, 0);
    assert!(help.contains("--listing"), "{help}");
    let dir = tempfile::tempdir().expect("tempdir");
    let bin = dir.path().join("reflex.aer");
    let (code, _, err) = snn(&[
        "compile",
        "examples/reflex.snn",
        "--emit",
        "aer",
        "-o",
        s(&bin),
    ]);
    assert_eq!(code, 0, "{err}");
    let words = std::fs::read(&bin).expect("aer words").len() / 4;
    let (code, out, err) = snn(&[
        "compile",
        "examples/reflex.snn",
        "--emit",
        "aer",
        "--listing",
    ]);
    assert_eq!(code, 0, "{err}");
    // One `index  0xWORD  meaning` line per word of the binary stream, in order.
    assert_eq!(out.lines().count(), words, "{out}");
    let first = out.lines().next().expect("a line");
    assert!(first.starts_with("     0  0x"), "{first}");
    let last = format!("{:6}  0x", words - 1);
    assert!(
        out.lines().last().expect("a line").starts_with(&last),
        "{out}"
    );
    // `--listing` means nothing for the other outputs: say so rather than ignore it.
    let (code, _, err) = snn(&[
        "compile",
        "examples/reflex.snn",
        "--emit",
        "ir",
        "--listing",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("`--listing` applies to `--emit aer` only"),
        "{err}"
    );
}

#[test]
fn emit_dot_draws_the_population_graph_deterministically() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(
        dir.path().join("net.snn"),
        "pop a[2];\npop b[2];\npop c[1];\n\
         connect a -> b one_to_one +2;\nconnect b -> c all -1;\n\
         command go: excite a at 200 Hz;\n",
    );
    let (code, out, err) = snn(&["compile", s(&src), "--emit", "dot"]);
    assert_eq!(code, 0, "{err}");
    assert_contains_all(
        &out,
        &[
            "digraph network {",
            "\"a\" [label=\"a[2]\"];",
            "\"c\" [label=\"c[1]\"];",
            "\"a\" -> \"b\" [label=",
            "+2 x2\", arrowhead=normal];",
            "\"b\" -> \"c\" [label=",
            "-1 x2\", arrowhead=tee];",
        ],
    );
    assert!(out.ends_with("}\n"), "{out}");
    let (_, again, _) = snn(&["compile", s(&src), "--emit", "dot"]);
    assert_eq!(out, again);
    // The shipped controller draws too, every population named once.
    let (code, out, err) = snn(&["compile", "examples/controller.snn", "--emit", "dot"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("\"ms\" [label="), "{out}");
}
