//! Images with correct checksums but impossible content (2³² − 1 bins, a command of 2³² − 1
//! values, a sensor range of ±10³⁰⁸, a zero tap window), and `.snn` sensor ranges beyond the
//! bound: every command refuses them with exit 1 and the item at fault, under a 2 GB
//! address-space limit (the abort they caused asked for 103 GB).

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{NET, s, snn};
use snn_rolls::binary;
use snn_rolls::{ChipImage, CommandKind};

/// The fixture compiled by `snn compile` into `dir/good.rolls`, and its image.
fn good(dir: &Path) -> (PathBuf, ChipImage) {
    let src = dir.join("net.snn");
    std::fs::write(&src, NET).expect("write source");
    let out = dir.join("good.rolls");
    let (code, _, err) = snn(&["compile", s(&src), "-o", s(&out)]);
    assert_eq!(code, 0, "{err}");
    let img = binary::decode(&std::fs::read(&out).expect("read image")).expect("valid image");
    (out, img)
}

/// `img` written with correct checksums (it does not validate) to `dir/name`.
fn write_bad(dir: &Path, name: &str, img: &ChipImage) -> PathBuf {
    assert!(img.validate().is_err(), "{name} must be invalid");
    let path = dir.join(name);
    let bytes = binary::encode_unchecked(img).expect("encodes");
    std::fs::write(&path, bytes).expect("write image");
    path
}

/// `snn ARGS` under `ulimit -v` of 2 GB: (exit code, stderr).
fn snn_limited(args: &[&str]) -> (i32, String) {
    let out = Command::new("sh")
        .arg("-c")
        .arg("ulimit -v 2000000 && exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_snn"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run sh");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn huge_bins_and_command_sizes_are_refused_by_run_under_a_memory_limit() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (_, img) = good(dir.path());
    let exp = dir.path().join("exp.toml");
    std::fs::write(&exp, "duration = \"1 s\"\n").expect("write experiment");

    let mut bins = img.clone();
    bins.sensors[0].bins = u32::MAX;
    let mut size = img.clone();
    let k = size
        .commands
        .iter()
        .position(|c| matches!(c.kind, CommandKind::Select(_)))
        .expect("a select command");
    size.commands[k].kind = CommandKind::Select(u32::MAX);
    let cases = [
        (
            write_bad(dir.path(), "bins.rolls", &bins),
            "4294967295 bins, a sensor has 1..=256",
        ),
        (
            write_bad(dir.path(), "size.rolls", &size),
            "select 4294967295: a select command has 1..=256 values",
        ),
    ];
    for (path, why) in &cases {
        let out = dir.path().join("out");
        let (code, err) = snn_limited(&["run", s(path), "--experiment", s(&exp), "--out", s(&out)]);
        assert_eq!(code, 1, "{err}");
        assert!(
            err.contains(&format!("{}: not a valid ROLLS image: byte ", s(path))),
            "{err}"
        );
        assert!(err.contains("section `io`: invalid image"), "{err}");
        assert!(err.contains(why), "{err}");
        assert!(!out.exists(), "nothing is written");
    }
}

#[test]
fn every_reader_refuses_an_invalid_image_with_the_same_message() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (good_path, img) = good(dir.path());
    let mut range = img.clone();
    range.sensors[0].lo = -1e308;
    range.sensors[0].hi = 1e308;
    let mut window = img.clone();
    window.taps[0].window_s = 0.0;
    let mut empty = img.clone();
    empty.taps[0].neurons.clear();
    let cases = [
        (
            write_bad(dir.path(), "range.rolls", &range),
            "is not within ±1e6",
        ),
        (
            write_bad(dir.path(), "window.rolls", &window),
            "window 0 s is outside 0.001 ..= 10 s",
        ),
        (
            write_bad(dir.path(), "empty.rolls", &empty),
            "counts no neuron",
        ),
    ];
    let out = dir.path().join("o");
    let exp = dir.path().join("exp.toml");
    std::fs::write(&exp, "duration = \"1 s\"\n").expect("write experiment");
    for (path, why) in &cases {
        let runs: [Vec<&str>; 4] = [
            vec!["inspect", s(path)],
            vec!["diff", s(&good_path), s(path)],
            vec!["profile", "--chip", "1", "--biases", s(path)],
            vec!["run", s(path), "--experiment", s(&exp), "--out", s(&out)],
        ];
        for args in &runs {
            let (code, err) = snn_limited(args);
            assert_eq!(code, 1, "{args:?}: {err}");
            assert!(
                err.contains(&format!("{}: not a valid ROLLS image: byte ", s(path))),
                "{args:?}: {err}"
            );
            assert!(err.contains(why), "{args:?}: {err}");
        }
    }
}

#[test]
fn a_snn_sensor_range_of_plus_minus_1e308_is_a_located_error() {
    let dir = tempfile::tempdir().expect("temp dir");
    // The language has no exponents: 1e308 is written out (309 digits), and 400 digits read
    // as infinity.
    for digits in [308, 400] {
        let big = format!("1{}", "0".repeat(digits));
        let src = dir.path().join(format!("range{digits}.snn"));
        let text = format!(
            "pop g[1];\nsensor imu: gyro bins(1, -{big} .. {big}) -> g at 100 Hz;\n\
             motor m = count(g, 100 ms);\n"
        );
        std::fs::write(&src, text).expect("write source");
        for cmd in ["check", "compile"] {
            let out = dir.path().join("x.rolls");
            let mut args = vec![cmd, s(&src)];
            if cmd == "compile" {
                args.extend(["-o", s(&out)]);
            }
            let (code, _, err) = snn(&args);
            assert_eq!(code, 1, "{err}");
            assert!(err.contains("E0707"), "{err}");
            assert!(err.contains("sensor value range out of bounds"), "{err}");
            assert!(
                err.contains(&format!("range{digits}.snn:2:26")),
                "located at the lower end: {err}"
            );
            assert!(!out.exists());
        }
    }
}
