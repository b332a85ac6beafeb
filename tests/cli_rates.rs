//! The rate checks (issue #18): a `gate active` inverter whose drive cannot work is a located
//! error (E1110), and a drive that leaves its neurons predicted silent (W1040) or saturated
//! (W1041) warns at the drive, in `snn check` and `snn compile` alike.

mod common;

use common::{assert_contains_all, s, snn, write_file};

#[test]
fn the_issues_gate_active_program_is_refused_at_the_gate() {
    // Its inverter cannot be held silent by `teacher` through level -3 and still silence `cue`
    // (400 Hz on row 3) at the default level currents: before, it compiled and learned anyway.
    let f = "tests/fixtures/gate_active_issue.snn";
    for args in [vec!["check", f], vec!["compile", f, "--emit", "text"]] {
        let cmd = args[0];
        let (code, _, err) = snn(&args);
        assert_eq!(code, 1, "{cmd}: {err}");
        assert_contains_all(
            &err,
            &[
                "E1110",
                "gate_active_issue.snn:8:33",
                "predicted 119 Hz",
                "weight_unit",
            ],
        );
    }
    // With stronger level currents the same network compiles, warning only about `g`.
    let (code, _, err) = snn(&["check", "tests/fixtures/gate_active.snn"]);
    assert_eq!(code, 0, "{err}");
    assert!(!err.contains("E1110"), "{err}");
}

#[test]
fn a_tonic_drive_below_threshold_warns_at_the_drive() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The tutorial's first step as it was: 400 Hz on the default row 0 (gain 1/8).
    let src = write_file(
        dir.path().join("drive.snn"),
        "const N = 5;\n\npop drive[N] {\n    tonic 400 Hz;\n}\n",
    );
    for cmd in ["check", "compile"] {
        let out = dir.path().join("drive.rolls");
        let args: Vec<&str> = if cmd == "check" {
            vec![cmd, s(&src)]
        } else {
            vec![cmd, s(&src), "-o", s(&out)]
        };
        let (code, _, err) = snn(&args);
        assert_eq!(code, 0, "a warning is not an error: {err}");
        assert_contains_all(
            &err,
            &[
                "W1040",
                "drive.snn:4:5",
                "the tonic drive leaves all 5 of its neurons predicted silent",
                "predicted 0 Hz",
                "row 1 at 400 Hz gives about 47 Hz",
            ],
        );
    }
    // On row 3 it fires, and nothing warns.
    let fixed = write_file(
        dir.path().join("row3.snn"),
        "pop drive[5] {\n    tonic 400 Hz row 3;\n}\n",
    );
    let (code, _, err) = snn(&["check", s(&fixed)]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
}

#[test]
fn a_drive_near_threshold_warns_per_command_and_an_inhibiting_one_does_not() {
    let dir = tempfile::tempdir().expect("tempdir");
    // 500 Hz on row 0 fires a nominal neuron at about 22 Hz, too close to threshold for
    // every chip; each value is evaluated alone, one warning per command.
    let src = write_file(
        dir.path().join("near.snn"),
        "pop a[3];\npop b[3] {\n    tonic 400 Hz row 3;\n}\n\
         command set_a[3]: excite a at 500 Hz;\n\
         command stop_b[3]: inhibit b at 400 Hz row 3;\n",
    );
    let (code, _, err) = snn(&["check", s(&src)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err.matches("W1040").count(), 1, "{err}");
    assert_contains_all(
        &err,
        &[
            "near.snn:5:19",
            "command `set_a`",
            "3 of its 3 values, each on its own",
            "predicted 22 Hz",
        ],
    );
}

#[test]
fn a_drive_near_the_refractory_limit_warns_saturated() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = write_file(
        dir.path().join("sat.snn"),
        "params { refractory = 8 ms; }\npop p[2] {\n    tonic 5000 Hz row 3;\n}\n",
    );
    let (code, _, err) = snn(&["check", s(&src)]);
    assert_eq!(code, 0, "{err}");
    assert_contains_all(
        &err,
        &[
            "W1041",
            "sat.snn:3:5",
            "near the refractory limit",
            "predicted 119 Hz, the limit is 126 Hz",
        ],
    );
}
