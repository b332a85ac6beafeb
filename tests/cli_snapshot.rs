//! `snn snapshot` and the logical `snn diff` (docs/snapshots.md): the workflow end to end in a
//! fresh folder outside the repository, the repository's own snapshots, stability across
//! machines, pending files, pruning, format versions, `snn.toml` and hostile inputs.

mod common;

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::{s, snn, write_file};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Runs `snn` in folder `cwd` with `env` set and `CI` unset: (exit code, stdout, stderr).
fn snn_in(cwd: &Path, args: &[&str], env: &[(&str, &str)]) -> (i32, String, String) {
    let mut c = Command::new(env!("CARGO_BIN_EXE_snn"));
    c.args(args).current_dir(cwd).env_remove("CI");
    for (k, v) in env {
        c.env(k, v);
    }
    let out = c.output().expect("run snn");
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (
        out.status.code().unwrap_or(-1),
        text(&out.stdout),
        text(&out.stderr),
    )
}

fn copy(from: &str, to: &Path) -> PathBuf {
    fs::copy(Path::new(ROOT).join(from), to).unwrap_or_else(|e| panic!("{from}: {e}"));
    to.to_path_buf()
}

fn read(p: &Path) -> String {
    fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// A fresh project: reflex.snn and adder.snn with chip 1's profile in a temporary folder.
fn project() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("tempdir");
    copy("examples/reflex.snn", &dir.path().join("reflex.snn"));
    copy("examples/adder.snn", &dir.path().join("adder.snn"));
    copy(
        "examples/profiles/chip1.toml",
        &dir.path().join("chip1.toml"),
    );
    dir
}

/// Replaces `from` by `to` in file `p`; the edit must change the file, or the test would
/// prove nothing.
fn edit(p: &Path, from: &str, to: &str) {
    let text = read(p);
    assert!(text.contains(from), "no `{from}` in {}", p.display());
    fs::write(p, text.replace(from, to)).unwrap();
}

/// Asserts that a run exited 1 with `needle` on standard error.
fn assert_fails((code, _, err): (i32, String, String), needle: &str) {
    assert_eq!(code, 1, "{err}");
    assert!(err.contains(needle), "no `{needle}` in: {err}");
}

/// [`project`] with its snapshots recorded.
fn recorded() -> tempfile::TempDir {
    let dir = project();
    let (code, _, err) = snapshot(dir.path(), &["--update"]);
    assert_eq!(code, 0, "{err}");
    dir
}

const P: [&str; 2] = ["--profile", "chip1.toml"];

fn snapshot(dir: &Path, extra: &[&str]) -> (i32, String, String) {
    let mut args = vec!["snapshot", "."];
    args.extend_from_slice(&P);
    args.extend_from_slice(extra);
    snn_in(dir, &args, &[])
}

#[test]
fn the_workflow_end_to_end_in_a_fresh_folder() {
    let dir = project();
    let d = dir.path();
    // Nothing recorded yet: both missing, exit 1.
    let (code, out, err) = snapshot(d, &["--no-pending"]);
    assert_eq!((code, out.as_str()), (1, "0 passed, 2 failed\n"), "{err}");
    assert!(err.contains("no snapshot"), "{err}");
    let (code, out, err) = snapshot(d, &["--update"]);
    assert_eq!(
        (code, out.as_str()),
        (0, "0 passed, 0 failed, 2 updated\n"),
        "{err}"
    );
    assert!(d.join("snapshots/reflex.snap").is_file());
    assert_eq!(snapshot(d, &[]).1, "2 passed, 0 failed\n");
    // A comment-only edit leaves every snapshot equal.
    let reflex = d.join("reflex.snn");
    let src = read(&reflex);
    fs::write(
        &reflex,
        format!("// reviewed\n{}", src.replace(";\n", "; // note\n")),
    )
    .unwrap();
    let (code, out, err) = snapshot(d, &[]);
    assert_eq!((code, out.as_str()), (0, "2 passed, 0 failed\n"), "{err}");
    // A weight edit fails, naming the projection in the unified diff.
    edit(&reflex, "map(k -> 0..=k) +3", "map(k -> 0..=k) +2");
    let (code, out, err) = snapshot(d, &["--no-pending"]);
    assert_eq!((code, out.as_str()), (1, "1 passed, 1 failed\n"), "{err}");
    assert!(err.contains("./reflex.snn: snapshot differs"), "{err}");
    assert!(err.contains("@@"), "{err}");
    assert!(
        err.contains(" projection \"sense -> drive (map)\""),
        "{err}"
    );
    assert!(err.contains("\n-  L+3 -> level +3"), "{err}");
    assert!(err.contains("\n+  L+2 -> level +2"), "{err}");
    // Recorded again, it passes.
    assert_eq!(snapshot(d, &["--update"]).0, 0);
    assert_eq!(snapshot(d, &[]).1, "2 passed, 0 failed\n");
}

#[test]
fn the_examples_and_the_compile_corpus_match_their_committed_snapshots() {
    let (code, out, err) = snn(&["snapshot", "examples", "--no-pending"]);
    assert_eq!(
        (code, out.as_str()),
        (0, "9 passed, 0 failed, 1 skipped\n"),
        "run `snn snapshot examples --update` after a deliberate change: {err}"
    );
    let (code, out, err) = snn(&["snapshot", "tests/corpus/compile", "--no-pending"]);
    assert_eq!((code, out.as_str()), (0, "12 passed, 0 failed\n"), "{err}");
}

#[test]
fn snapshots_are_byte_identical_in_another_folder_locale_and_time_zone() {
    let dir = tempfile::tempdir().expect("tempdir");
    let copy_tree = |rel: &str| {
        let to = dir.path().join(rel);
        fs::create_dir_all(&to).unwrap();
        for e in fs::read_dir(Path::new(ROOT).join(rel)).unwrap() {
            let p = e.unwrap().path();
            if p.is_file() {
                fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
            }
        }
    };
    for rel in ["examples", "examples/tutorial", "examples/profiles"] {
        copy_tree(rel);
    }
    let env = [
        ("LC_ALL", "de_DE.UTF-8"),
        ("LANG", "fr_FR.UTF-8"),
        ("TZ", "Pacific/Chatham"),
    ];
    // Written afresh from another working folder (the copy's parent's parent).
    let cwd = dir.path().join("examples/tutorial");
    let (code, _, err) = snn_in(&cwd, &["snapshot", "..", "--update"], &env);
    assert_eq!(code, 0, "{err}");
    let mut compared = 0;
    for sub in ["examples/snapshots", "examples/tutorial/snapshots"] {
        for e in fs::read_dir(Path::new(ROOT).join(sub)).unwrap() {
            let p = e.unwrap().path();
            let fresh = dir.path().join(sub).join(p.file_name().unwrap());
            assert_eq!(
                fs::read(&fresh).unwrap(),
                fs::read(&p).unwrap(),
                "{} differs from the committed one",
                fresh.display()
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 9);
}

#[test]
fn pending_files_are_accepted_or_rejected() {
    let dir = recorded();
    let d = dir.path();
    let reflex = d.join("reflex.snn");
    edit(&reflex, "+3;", "+2;");
    let pending = d.join("snapshots/reflex.snap.new");
    // On CI no pending file is written.
    let mut args = vec!["snapshot", "."];
    args.extend_from_slice(&P);
    let (code, _, _) = snn_in(d, &args, &[("CI", "true")]);
    assert_eq!(code, 1);
    assert!(!pending.exists());
    let (code, out, err) = snapshot(d, &[]);
    assert_eq!(
        (code, out.as_str()),
        (1, "1 passed, 1 failed, 1 pending\n"),
        "{err}"
    );
    assert!(pending.is_file(), "{err}");
    let (code, out, _) = snn_in(d, &["snapshot", ".", "--reject"], &[]);
    assert_eq!((code, out.as_str()), (0, "1 rejected\n"));
    assert!(!pending.exists());
    assert_eq!(snapshot(d, &[]).0, 1);
    let (code, out, _) = snn_in(d, &["snapshot", ".", "--accept"], &[]);
    assert_eq!((code, out.as_str()), (0, "1 accepted\n"));
    assert!(!pending.exists());
    assert_eq!(snapshot(d, &[]).1, "2 passed, 0 failed\n");
    // A stale pending file goes once the program matches again.
    fs::write(&pending, "stale").unwrap();
    assert_eq!(snapshot(d, &[]).0, 0);
    assert!(!pending.exists());
    // `--accept` with `--update` is a wrong command line.
    assert_eq!(
        snn_in(d, &["snapshot", ".", "--accept", "--update"], &[]).0,
        2
    );
    assert_eq!(snn_in(d, &["snapshot", ".", "--prune"], &[]).0, 2);
}

#[test]
fn orphaned_snapshots_are_noted_and_pruned() {
    let dir = recorded();
    let d = dir.path();
    fs::remove_file(d.join("adder.snn")).unwrap();
    let (code, out, err) = snapshot(d, &[]);
    assert_eq!((code, out.as_str()), (0, "1 passed, 0 failed\n"), "{err}");
    assert!(err.contains("adder.snap has no program"), "{err}");
    let (code, out, err) = snapshot(d, &["--update", "--prune"]);
    assert_eq!(
        (code, out.as_str()),
        (0, "1 passed, 0 failed, 1 pruned\n"),
        "{err}"
    );
    assert!(!d.join("snapshots/adder.snap").exists());
    assert!(d.join("snapshots/reflex.snap").exists());
}

#[test]
fn an_older_format_says_so_instead_of_a_diff() {
    let dir = recorded();
    let d = dir.path();
    let snap = d.join("snapshots/reflex.snap");
    edit(&snap, "format: 1\n", "format: 0\n");
    let (code, out, err) = snapshot(d, &[]);
    assert_eq!((code, out.as_str()), (1, "1 passed, 1 failed\n"), "{err}");
    assert!(err.contains("format changed"), "{err}");
    assert!(err.contains("run `snn snapshot --update`"), "{err}");
    assert!(!err.contains("@@"), "no diff: {err}");
    assert!(!d.join("snapshots/reflex.snap.new").exists());
    assert_eq!(snapshot(d, &["--update"]).0, 0);
}

#[test]
fn snn_toml_is_found_above_each_program_and_flags_override_it() {
    let dir = tempfile::tempdir().expect("tempdir");
    let d = dir.path();
    fs::create_dir_all(d.join("nets/deep")).unwrap();
    fs::create_dir_all(d.join("profiles")).unwrap();
    copy(
        "examples/profiles/chip1.toml",
        &d.join("profiles/chip1.toml"),
    );
    copy("examples/reflex.snn", &d.join("nets/deep/reflex.snn"));
    copy("examples/adder.snn", &d.join("nets/adder.snn"));
    write_file(
        d.join("snn.toml"),
        "[snapshot]\nprofile = \"profiles/chip1.toml\"\nseed = 4\n\n\
         [[snapshot.program]]\npath = \"nets/adder.snn\"\nseed = 7\nplacement = \"naive\"\n",
    );
    // Run from inside the tree: the file is found by walking up from each program.
    let (code, _, err) = snn_in(&d.join("nets"), &["snapshot", ".", "--update"], &[]);
    assert_eq!(code, 0, "{err}");
    let reflex = read(&d.join("nets/deep/snapshots/reflex.snap"));
    assert!(
        reflex.contains("\nprofile: chip1.toml (blake3 "),
        "{reflex}"
    );
    assert!(
        reflex.contains("\nseed: 4\nplacement: mismatch\n"),
        "{reflex}"
    );
    let adder = read(&d.join("nets/snapshots/adder.snap"));
    assert!(adder.contains("\nseed: 7\nplacement: naive\n"), "{adder}");
    // A flag overrides the file: the snapshots no longer match.
    let (code, out, _) = snn_in(d, &["snapshot", "nets", "--seed", "4", "--no-pending"], &[]);
    assert_eq!((code, out.as_str()), (1, "1 passed, 1 failed\n"));
    // A nearer snn.toml wins: an ideal chip for the deep folder.
    write_file(d.join("nets/deep/snn.toml"), "[snapshot]\nseed = 4\n");
    let (code, out, err) = snn_in(d, &["snapshot", "nets", "--no-pending"], &[]);
    assert_eq!((code, out.as_str()), (1, "1 passed, 1 failed\n"));
    assert!(err.contains("+profile: ideal (blake3 built-in)"), "{err}");
    // An error in the file is located and fails the programs under it, reported once.
    write_file(
        d.join("nets/deep/snn.toml"),
        "[snapshot]\nseed = \"four\"\n",
    );
    let (code, _, err) = snn_in(d, &["snapshot", "nets", "--no-pending"], &[]);
    assert_eq!(code, 1);
    assert_eq!(err.matches("snn.toml:2:8: error: ").count(), 1, "{err}");
    // A profile that cannot be read is located at its setting.
    write_file(
        d.join("nets/deep/snn.toml"),
        "[snapshot]\nprofile = \"nope.toml\"\n",
    );
    assert_fails(
        snn_in(d, &["snapshot", "nets/deep", "--no-pending"], &[]),
        "snn.toml:2:11: the profile named here cannot be read",
    );
}

#[test]
fn diff_speaks_of_populations_projections_and_biases_by_name() {
    let dir = project();
    let d = dir.path();
    let heavier = write_file(
        d.join("heavier.snn"),
        read(&d.join("reflex.snn")).replace("+3;", "+2;"),
    );
    let (code, out, err) = snn_in(
        d,
        &["diff", "reflex.snn", s(&heavier), "--profile", "chip1.toml"],
        &[],
    );
    assert_eq!(code, 1, "{err}");
    assert_eq!(
        out,
        "changed projection \"sense -> drive (map)\": - L+3 -> level +3 (+3.000, error \
         +0.000) x6; + L+2 -> level +2 (+2.000, error +0.000) x6\n"
    );
    // Another seed moves populations: named first, physical numbers after.
    let (code, out, _) = snn_in(d, &["diff", "reflex.snn", "reflex.snn", "--seed", "0"], &[]);
    assert_eq!((code, out.as_str()), (0, "placements are identical\n"));
    // A source against its snapshot.
    assert_eq!(snapshot(d, &["--update"]).0, 0);
    let (code, out, _) = snn_in(
        d,
        &[
            "diff",
            "snapshots/reflex.snap",
            "reflex.snn",
            "--profile",
            "chip1.toml",
        ],
        &[],
    );
    assert_eq!((code, out.as_str()), (0, "placements are identical\n"));
    let (code, out, _) = snn_in(d, &["diff", "snapshots/reflex.snap", "reflex.snn"], &[]);
    assert_eq!(code, 1);
    assert!(out.contains("changed header profile: "), "{out}");
    assert!(out.contains("\nmoved population sense: neurons: "), "{out}");
    // A bias change is named by the bias.
    let slower = write_file(
        d.join("slower.snn"),
        read(&d.join("reflex.snn")).replace("tau_mem = 20 ms", "tau_mem = 30 ms"),
    );
    let (code, out, _) = snn_in(d, &["diff", "reflex.snn", s(&slower)], &[]);
    assert_eq!(code, 1);
    assert!(out.starts_with("changed bias IF_TAU2_N: "), "{out}");
    // An image against a source is a wrong command line.
    let img = d.join("r.rolls");
    assert_eq!(
        snn_in(d, &["compile", "reflex.snn", "-o", s(&img)], &[]).0,
        0
    );
    assert_eq!(snn_in(d, &["diff", s(&img), "reflex.snn"], &[]).0, 2);
}

#[test]
fn hostile_programs_fail_alone_with_located_diagnostics() {
    let dir = recorded();
    let d = dir.path();
    write_file(
        d.join("broken.snn"),
        "pop a[2];\nconnect a -> b one_to_one +1;\n",
    );
    let (code, out, err) = snapshot(d, &["--no-pending"]);
    assert_eq!((code, out.as_str()), (1, "2 passed, 1 failed\n"), "{err}");
    assert!(err.contains("broken.snn:2:14"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    fs::remove_file(d.join("broken.snn")).unwrap();
    #[cfg(unix)]
    {
        // A link loop is searched once; a dangling program link is an error of its own.
        std::os::unix::fs::symlink(d, d.join("loop")).unwrap();
        std::os::unix::fs::symlink(d.join("missing"), d.join("gone.snn")).unwrap();
        let (code, out, err) = snapshot(d, &["--no-pending"]);
        assert_eq!((code, out.as_str()), (1, "2 passed, 0 failed\n"), "{err}");
        assert!(err.contains("gone.snn: cannot read"), "{err}");
        fs::remove_file(d.join("gone.snn")).unwrap();
    }
    // A folder without programs fails rather than passing by checking nothing.
    assert_fails(
        snn_in(d, &["snapshot", "snapshots"], &[]),
        "no `.snn` program",
    );
    // A file past the input limit is refused without reading it all.
    let huge = fs::File::create(d.join("huge.snn")).unwrap();
    huge.set_len(17 << 20).unwrap();
    assert_fails(
        snapshot(d, &["--no-pending"]),
        "huge.snn: larger than the 16 MiB limit",
    );
}

#[test]
fn every_option_of_snapshot_and_diff_is_documented() {
    let doc = read(&Path::new(ROOT).join("docs/cli.md"));
    let section = |name: &str| {
        let start = doc.find(&format!("\n## {name}\n")).expect(name);
        let rest = &doc[start + 1..];
        rest[..rest[3..].find("\n## ").map_or(rest.len(), |k| k + 3)].to_owned()
    };
    for cmd in ["snapshot", "diff"] {
        let (code, help, _) = snn(&[cmd, "--help"]);
        assert_eq!(code, 0);
        let text = section(&format!("snn {cmd}"));
        let options: Vec<&str> = help
            .split_whitespace()
            .filter(|w| w.starts_with("--") && *w != "--help")
            .collect();
        assert!(options.len() >= 3, "{help}");
        for o in options {
            assert!(
                text.contains(o),
                "docs/cli.md's `snn {cmd}` section lacks {o}"
            );
        }
    }
    assert!(Path::new(ROOT).join("docs/snapshots.md").is_file());
}
