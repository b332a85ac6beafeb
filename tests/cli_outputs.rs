//! Every output path of the command line may name folders that do not exist yet: they are
//! created (as `mkdir -p` would) and the file is still written atomically. A command that fails
//! before writing creates no folder, and a parent that is a file is an error naming it.
//! (`snn profile -o` into new folders: `cli_run.rs`, `profile_writes_a_profile_the_compiler_reads`.)

mod common;

use common::{names, run, s, snn, snn_to, write_file};

const REFLEX: &str = "examples/reflex.snn";

#[test]
fn compile_creates_missing_folders_for_every_emit() {
    let dir = tempfile::tempdir().expect("tempdir");
    let image = dir.path().join("build/x/reflex.rolls");
    let (code, _, err) = snn(&["compile", REFLEX, "-o", s(&image)]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&image).expect("image written");
    snn_rolls::binary::decode(&bytes).expect("a valid image");
    assert_eq!(
        names(&dir.path().join("build/x")),
        ["reflex.rolls"],
        "no temporary"
    );
    // A text stage and the AER words, each into its own new folder.
    let text = dir.path().join("text/a/b/reflex.txt");
    assert_eq!(
        snn(&["compile", REFLEX, "--emit", "text", "-o", s(&text)]).0,
        0
    );
    assert!(
        std::fs::read_to_string(&text)
            .expect("text written")
            .starts_with("rolls-image 2\n")
    );
    let aer = dir.path().join("aer/reflex.aer");
    assert_eq!(
        snn(&["compile", REFLEX, "--emit", "aer", "-o", s(&aer)]).0,
        0
    );
    assert!(std::fs::metadata(&aer).expect("aer written").len() > 0);
}

#[test]
fn a_failed_compile_creates_no_folder_and_a_file_parent_is_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("never/out.rolls");
    let (code, _, err) = snn(&[
        "compile",
        "tests/corpus/check/three_mistakes.snn",
        "-o",
        s(&out),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(!dir.path().join("never").exists(), "nothing created");
    let plain = write_file(dir.path().join("plain"), "keep");
    let (code, _, err) = snn(&["compile", REFLEX, "-o", s(&plain.join("out.rolls"))]);
    assert_eq!(code, 1);
    assert!(
        err.contains("plain: cannot create folder"),
        "names the path: {err}"
    );
    assert_eq!(std::fs::read_to_string(&plain).expect("read"), "keep");
}

#[test]
fn run_creates_nested_output_folders() {
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = write_file(
        dir.path().join("hold.toml"),
        "duration = \"1 s\"\nchip_seed = 3\nplant_seed = 1\n\
         [[event]]\nat = \"0 s\"\nset = \"goal\"\nvalue = 1\n",
    );
    // `reflex.snn` has no goal command: use a network that has one.
    let src = write_file(
        dir.path().join("net.snn"),
        "const N = 2;\npop sense[N];\npop drive[N] {\n    tonic 800 Hz;\n}\n\
         sensor imu: gyro bins(N, 0 .. 2000) -> sense at 800 Hz;\n\
         command goal[N]: excite drive at 800 Hz;\n\
         motor wheel = count(drive, 100 ms) * 4.5 clamp 0 .. 100;\n",
    );
    let out = dir.path().join("runs/2026/first");
    let (code, _, err) = run(&src, &exp, &out, &[]);
    assert_eq!(code, 0, "{err}");
    let files = names(&out);
    for f in ["image.rolls", "profile.toml", "spikes.csv", "summary.json"] {
        assert!(files.iter().any(|n| n == f), "{f} in {files:?}");
    }
}

/// A reader that has closed the pipe (`snn inspect x.rolls | head`) ends the output, not the
/// command: no panic, and the command's own exit status (the read end is closed before the
/// command starts, so every write fails with a broken pipe).
#[test]
fn a_closed_standard_output_is_not_a_panic() {
    let dir = tempfile::tempdir().expect("temp dir");
    let img = dir.path().join("c.rolls");
    let (code, _, err) = snn(&["compile", "examples/controller.snn", "-o", s(&img)]);
    assert_eq!(code, 0, "{err}");
    let other = dir.path().join("naive.rolls");
    let (code, _, err) = snn(&[
        "compile",
        "examples/controller.snn",
        "--placement",
        "naive",
        "-o",
        s(&other),
    ]);
    assert_eq!(code, 0, "{err}");
    for (args, want) in [
        (vec!["version"], 0),
        (vec!["inspect", s(&img)], 0),
        (
            vec!["compile", "examples/controller.snn", "--emit", "ir"],
            0,
        ),
        // `diff` exits 1 when the images differ, with or without a reader.
        (vec!["diff", s(&img), s(&other)], 1),
    ] {
        let (reader, writer) = std::io::pipe().expect("pipe");
        drop(reader);
        let (code, _, err) = snn_to(&args, writer.into());
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert_eq!(code, want, "{args:?}: {err}");
        assert!(
            err.is_empty(),
            "{args:?}: a closed pipe is not an error: {err}"
        );
    }
}
