//! Hostile and broken output paths: `-o` onto a device, a FIFO, a symbolic link or the input
//! itself, and `--out` folders that must always hold one complete run (two runs into one
//! folder, a foreign folder, a killed run, Ctrl-C). `docs/cli.md`, "Output guarantees".

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{run, s, snn, write_file};
use serde_json::Value;

const REFLEX: &str = "examples/reflex.snn";

/// A short experiment for the two-goal network (`tests/fixtures/two_goals.snn`).
fn experiment(dir: &Path, name: &str, duration: &str) -> PathBuf {
    write_file(
        dir.join(name),
        format!(
            "duration = \"{duration}\"\nchip_seed = 3\nplant_seed = 1\n\
             [[event]]\nat = \"0 s\"\nset = \"goal\"\nvalue = 1\n"
        ),
    )
}

/// The two-goal network compiled to an image in `dir` (runs of an image skip profiling).
fn image(dir: &Path) -> PathBuf {
    let img = dir.join("net.rolls");
    let (code, _, err) = snn(&["compile", "tests/fixtures/two_goals.snn", "-o", s(&img)]);
    assert_eq!(code, 0, "{err}");
    img
}

/// The files under `dir`, as `/`-separated relative paths, sorted.
fn files_under(dir: &Path) -> Vec<String> {
    fn walk(root: &Path, rel: &Path, out: &mut Vec<String>) {
        for e in std::fs::read_dir(root.join(rel)).expect("read folder") {
            let e = e.expect("entry");
            let path = rel.join(e.file_name());
            if e.file_type().expect("type").is_dir() {
                walk(root, &path, out);
            } else {
                out.push(path.to_string_lossy().replace('\\', "/"));
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, Path::new(""), &mut out);
    out.sort();
    out
}

/// Verifies `dir` against the manifest in `dir/file`: every listed file has its size and
/// blake3 checksum, and the folder holds no other file (but `file` itself). Returns the parsed
/// `file`.
fn verify_manifest(dir: &Path, file: &str) -> Value {
    let text = std::fs::read_to_string(dir.join(file))
        .unwrap_or_else(|e| panic!("{}: {e}", dir.join(file).display()));
    let doc: Value = serde_json::from_str(&text).expect("JSON");
    let entries = doc["manifest"]
        .as_array()
        .unwrap_or_else(|| panic!("no manifest in {file}:\n{text}"));
    let mut listed = Vec::new();
    for e in entries {
        let path = e["path"].as_str().expect("path");
        let bytes = std::fs::read(dir.join(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert_eq!(e["bytes"].as_u64(), Some(bytes.len() as u64), "{path}");
        assert_eq!(
            e["blake3"].as_str(),
            Some(snn_rolls::binary::digest(&bytes).as_str()),
            "{path}"
        );
        listed.push(path.to_string());
    }
    listed.push(file.to_string());
    listed.sort();
    assert_eq!(
        files_under(dir),
        listed,
        "the folder holds exactly its manifest"
    );
    doc
}

/// The names in `dir` starting with `prefix`.
fn hidden_named(dir: &Path, prefix: &str) -> Vec<String> {
    std::fs::read_dir(dir)
        .expect("read folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(prefix))
        .collect()
}

/// Spawns the built `snn` with `args` from the repository root.
fn spawn(args: &[&str]) -> Child {
    Command::new(env!("CARGO_BIN_EXE_snn"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn snn")
}

/// Waits until `parent` holds a staging folder for `out` (the run is past its checks).
fn wait_for_staging(child: &mut Child, parent: &Path, out: &str) {
    let prefix = format!(".{out}.snn-staging-");
    let start = Instant::now();
    while hidden_named(parent, &prefix).is_empty() {
        if start.elapsed() > Duration::from_secs(60) || child.try_wait().expect("wait").is_some() {
            let _ = child.kill();
            panic!("no staging folder `{prefix}*` appeared");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// An examples folder (controller and the demo's three experiments) whose runs last an hour,
/// so a signal always finds them running.
fn hour_long_examples(dir: &Path) -> PathBuf {
    let exp = "duration = \"3600 s\"\nchip_seed = 2\nplant_seed = 4\n\
               [[event]]\nat = \"0 s\"\nset = \"goal\"\nvalue = 0\n\
               [[event]]\nat = \"2 s\"\nset = \"goal\"\nvalue = 1\n";
    common::two_goal_examples(dir, exp, 2, "500 ms")
}

/// Sends signal `sig` (`-INT`, `-KILL`) to `child` with kill(1).
fn signal(child: &Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .expect("kill")
        .success();
    assert!(ok, "kill {sig}");
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

#[cfg(unix)]
#[test]
fn o_into_a_fifo_writes_through_it() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().expect("tempdir");
    let fifo = dir.path().join("pipe");
    let ok = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(ok.success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(&fifo).expect("read the FIFO"))
    };
    let (code, _, err) = snn(&["compile", REFLEX, "-o", s(&fifo)]);
    assert_eq!(code, 0, "{err}");
    // Checked before joining: a FIFO renamed over leaves the reader waiting for ever.
    let ft = std::fs::symlink_metadata(&fifo)
        .expect("still there")
        .file_type();
    assert!(ft.is_fifo(), "still a FIFO: {ft:?}");
    let bytes = reader.join().expect("reader");
    snn_rolls::binary::decode(&bytes).expect("the image came through the FIFO");
}

#[cfg(unix)]
#[test]
fn o_into_a_character_device_writes_through_it() {
    use std::os::unix::fs::FileTypeExt;
    // Writing /dev/null and /dev/stdout needs no privilege once nothing is renamed over them.
    let (code, _, err) = snn(&["compile", REFLEX, "-o", "/dev/null"]);
    assert_eq!(code, 0, "{err}");
    let ft = std::fs::symlink_metadata("/dev/null")
        .expect("/dev/null")
        .file_type();
    assert!(ft.is_char_device(), "/dev/null is still a device: {ft:?}");
    let (code, stdout, err) = snn(&["compile", REFLEX, "--emit", "text", "-o", "/dev/stdout"]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.starts_with("rolls-image 2\n"), "{stdout}");
    // Creating a device node needs root: elsewhere the test ends here.
    if !is_root() {
        return;
    }
    let dir = tempfile::tempdir().expect("tempdir");
    let node = dir.path().join("n");
    let ok = Command::new("mknod")
        .args([s(&node), "c", "1", "3"])
        .status()
        .expect("mknod");
    assert!(ok.success());
    let (code, _, err) = snn(&["compile", REFLEX, "-o", s(&node)]);
    assert_eq!(code, 0, "{err}");
    let ft = std::fs::symlink_metadata(&node).expect("node").file_type();
    assert!(ft.is_char_device(), "the node is still a device: {ft:?}");
}

#[cfg(unix)]
#[test]
fn o_through_a_symbolic_link_writes_its_target() {
    let dir = tempfile::tempdir().expect("tempdir");
    let real = write_file(dir.path().join("real.rolls"), "old");
    let link = dir.path().join("link.rolls");
    std::os::unix::fs::symlink(&real, &link).expect("symlink");
    let (code, _, err) = snn(&["compile", REFLEX, "-o", s(&link)]);
    assert_eq!(code, 0, "{err}");
    let meta = std::fs::symlink_metadata(&link).expect("link");
    assert!(meta.file_type().is_symlink(), "the link stays a link");
    snn_rolls::binary::decode(&std::fs::read(&real).expect("target")).expect("an image");
    // A dangling link is refused, and stays as it was.
    let dangling = dir.path().join("dangling.rolls");
    std::os::unix::fs::symlink(dir.path().join("missing"), &dangling).expect("symlink");
    let (code, _, err) = snn(&["compile", REFLEX, "-o", s(&dangling)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("symbolic link to a missing file"), "{err}");
    assert!(
        std::fs::symlink_metadata(&dangling)
            .expect("link")
            .is_symlink()
    );
    assert!(!dir.path().join("missing").exists());
}

#[test]
fn o_onto_the_input_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let src = dir.path().join("s.snn");
    std::fs::copy(REFLEX, &src).expect("copy");
    let before = std::fs::read(&src).expect("read");
    // The same file by another spelling, and by a hard link.
    let dotted = dir.path().join(".").join("s.snn");
    let hard = dir.path().join("h.snn");
    std::fs::hard_link(&src, &hard).expect("hard link");
    for out in [&src, &dotted, &hard] {
        let (code, _, err) = snn(&["compile", s(&src), "-o", s(out)]);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("refusing to overwrite"), "{err}");
        assert_eq!(
            std::fs::read(&src).expect("read"),
            before,
            "{}",
            out.display()
        );
    }
    // `--profile p.toml -o p.toml`.
    let profile = dir.path().join("p.toml");
    let (code, _, err) = snn(&["profile", "--chip", "1", "-o", s(&profile)]);
    assert_eq!(code, 0, "{err}");
    let profile_text = std::fs::read(&profile).expect("profile");
    let (code, _, err) = snn(&[
        "compile",
        s(&src),
        "--profile",
        s(&profile),
        "-o",
        s(&profile),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("refusing to overwrite"), "{err}");
    assert_eq!(std::fs::read(&profile).expect("read"), profile_text);
    // `snn profile --biases x.snn -o x.snn`.
    let (code, _, err) = snn(&[
        "profile",
        "--chip",
        "1",
        "--biases",
        s(&src),
        "-o",
        s(&hard),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("refusing to overwrite"), "{err}");
    assert_eq!(std::fs::read(&src).expect("read"), before);
}

#[test]
fn out_holding_the_input_is_refused() {
    let dir = tempfile::tempdir().expect("tempdir");
    let exp = experiment(dir.path(), "e.toml", "1 s");
    let out = dir.path().join("out");
    let (code, _, err) = run(Path::new("tests/fixtures/two_goals.snn"), &exp, &out, &[]);
    assert_eq!(code, 0, "{err}");
    // Running the image of a previous run into that same folder would delete the image.
    let img = out.join("image.rolls");
    let before = std::fs::read(&img).expect("image");
    let (code, _, err) = run(&img, &exp, &out, &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("holds the input"), "{err}");
    assert_eq!(std::fs::read(&img).expect("image"), before);
    verify_manifest(&out, "summary.json");
}

#[test]
fn a_second_run_into_a_folder_replaces_the_first_entirely() {
    let dir = tempfile::tempdir().expect("tempdir");
    let out = dir.path().join("out");
    // The first run, from source, also writes image.rolls and profile.toml; the second, from
    // the image, does not: none of the first run's files may be left beside the second's.
    let first = experiment(dir.path(), "first.toml", "2 s");
    let (code, _, err) = run(Path::new("tests/fixtures/two_goals.snn"), &first, &out, &[]);
    assert_eq!(code, 0, "{err}");
    verify_manifest(&out, "summary.json");
    let img = image(dir.path());
    let second = experiment(dir.path(), "second.toml", "3 s");
    let (code, _, err) = run(&img, &second, &out, &[]);
    assert_eq!(code, 0, "{err}");
    let doc = verify_manifest(&out, "summary.json");
    assert_eq!(doc["duration_s"], 3.0);
    assert_eq!(doc["interrupted"], false);
    assert!(
        !out.join("image.rolls").exists(),
        "the first run's image is gone"
    );
    assert!(
        hidden_named(dir.path(), ".out.snn-").is_empty(),
        "nothing left aside"
    );
}

#[test]
fn a_foreign_folder_or_a_file_is_refused_and_untouched() {
    let dir = tempfile::tempdir().expect("tempdir");
    let img = image(dir.path());
    let exp = experiment(dir.path(), "e.toml", "1 s");
    let home = dir.path().join("home");
    std::fs::create_dir(&home).expect("mkdir");
    write_file(home.join("notes.txt"), "mine");
    let (code, stdout, err) = run(&img, &exp, &home, &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not an snn output folder"), "{err}");
    assert!(stdout.is_empty(), "refused before the run: {stdout}");
    assert_eq!(files_under(&home), ["notes.txt"]);
    assert!(hidden_named(dir.path(), ".home.snn-").is_empty());
    // A run folder with a file of the user's added is not replaced either.
    let out = dir.path().join("out");
    assert_eq!(run(&img, &exp, &out, &[]).0, 0);
    write_file(out.join("notes.txt"), "mine");
    let (code, _, err) = run(&img, &exp, &out, &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("notes.txt"), "{err}");
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).expect("read"),
        "mine"
    );
    // `snn demo` and `snn suite` check the same, before profiling anything.
    let (code, _, err) = snn(&["demo", "--out", s(&home)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not an snn output folder"), "{err}");
    let (code, _, err) = snn(&["suite", "--chips", "1", "--out", s(&home)]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("not an snn output folder"), "{err}");
    assert_eq!(files_under(&home), ["notes.txt"]);
    // A file where the folder should go.
    let plain = write_file(dir.path().join("plain"), "keep");
    let (code, _, err) = run(&img, &exp, &plain, &[]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("is not a folder"), "{err}");
    assert_eq!(std::fs::read_to_string(&plain).expect("read"), "keep");
}

#[test]
fn leftovers_of_a_killed_run_are_removed_by_the_next() {
    let dir = tempfile::tempdir().expect("tempdir");
    let img = image(dir.path());
    let exp = experiment(dir.path(), "e.toml", "1 s");
    let out = dir.path().join("out");
    assert_eq!(run(&img, &exp, &out, &[]).0, 0);
    // What a run killed mid-way leaves: a staging folder of a process that is gone, and (from
    // a version that wrote in place) a temporary trace inside the folder.
    let stale = dir.path().join(".out.snn-staging-2147483646");
    std::fs::create_dir(&stale).expect("mkdir");
    write_file(stale.join("trace.csv"), "t_s\n");
    write_file(out.join(".spikes.csv.tmp-2147483646"), "partial");
    let (code, _, err) = run(&img, &exp, &out, &[]);
    assert_eq!(code, 0, "{err}");
    assert!(!stale.exists(), "the stale staging folder is removed");
    verify_manifest(&out, "summary.json");
    assert!(hidden_named(dir.path(), ".out.snn-").is_empty());
}

#[test]
fn a_run_killed_mid_way_keeps_the_previous_folder() {
    let dir = tempfile::tempdir().expect("tempdir");
    let img = image(dir.path());
    let out = dir.path().join("out");
    let short = experiment(dir.path(), "short.toml", "2 s");
    assert_eq!(run(&img, &short, &out, &[]).0, 0);
    let before = verify_manifest(&out, "summary.json");
    let long = experiment(dir.path(), "long.toml", "3600 s");
    let mut child = spawn(&["run", s(&img), "--experiment", s(&long), "--out", s(&out)]);
    wait_for_staging(&mut child, dir.path(), "out");
    std::thread::sleep(Duration::from_millis(300));
    signal(&child, "-KILL");
    let _ = child.wait();
    let after = verify_manifest(&out, "summary.json");
    assert_eq!(after, before, "the previous run is intact");
    // The next run cleans up what the killed one left.
    assert_eq!(run(&img, &short, &out, &[]).0, 0);
    assert!(hidden_named(dir.path(), ".out.snn-").is_empty());
}

#[test]
fn ctrl_c_writes_the_run_so_far_and_exits_130() {
    let dir = tempfile::tempdir().expect("tempdir");
    let img = image(dir.path());
    let out = dir.path().join("out");
    let long = experiment(dir.path(), "long.toml", "3600 s");
    let mut child = spawn(&["run", s(&img), "--experiment", s(&long), "--out", s(&out)]);
    wait_for_staging(&mut child, dir.path(), "out");
    signal(&child, "-INT");
    let status = child.wait().expect("wait");
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = std::io::Read::read_to_string(&mut e, &mut err);
    }
    assert_eq!(status.code(), Some(130), "{err}");
    let doc = verify_manifest(&out, "summary.json");
    assert_eq!(doc["interrupted"], true, "{err}");
    let simulated = doc["duration_s"].as_f64().expect("duration");
    assert!(simulated < 3600.0, "stopped early: {simulated} s");
    let trace = std::fs::read_to_string(out.join("trace.csv")).expect("trace");
    assert!(trace.lines().count() > 1, "the trace so far is written");
    assert!(hidden_named(dir.path(), ".out.snn-").is_empty());
}

#[test]
fn ctrl_c_stops_a_suite_without_writing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let ex = hour_long_examples(dir.path());
    let out = dir.path().join("out");
    let mut child = spawn(&[
        "suite",
        "--chips",
        "1",
        "--sweeps",
        "1",
        "--examples",
        s(&ex),
        "--out",
        s(&out),
    ]);
    wait_for_staging(&mut child, dir.path(), "out");
    signal(&child, "-INT");
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130));
    assert!(!out.exists(), "an interrupted suite writes nothing");
    assert!(hidden_named(dir.path(), ".out.snn-").is_empty());
}

#[test]
fn ctrl_c_stops_a_demo_with_every_run_so_far() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().expect("tempdir");
    let ex = hour_long_examples(dir.path());
    let out = dir.path().join("out");
    let mut child = spawn(&[
        "demo",
        "--chip",
        "2",
        "--examples",
        s(&ex),
        "--out",
        s(&out),
    ]);
    // The demo reports `compiled ...` once profiling is done and the three runs start.
    let mut lines = std::io::BufReader::new(child.stderr.take().expect("stderr")).lines();
    let mut seen = String::new();
    for line in lines.by_ref() {
        let line = line.expect("stderr line");
        seen.push_str(&line);
        seen.push('\n');
        if line.starts_with("compiled ") {
            break;
        }
    }
    assert!(seen.contains("compiled "), "{seen}");
    std::thread::sleep(Duration::from_millis(500));
    signal(&child, "-INT");
    let rest: Vec<String> = lines.map_while(Result::ok).collect();
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130), "{seen}{}", rest.join("\n"));
    verify_manifest(&out, "manifest.json");
    for n in ["sweep", "stop_and_go", "learning"] {
        let doc = verify_manifest(&out.join(n), "summary.json");
        assert_eq!(doc["interrupted"], true, "{n}");
    }
    assert!(hidden_named(dir.path(), ".out.snn-").is_empty());
}

#[test]
fn a_second_ctrl_c_exits_at_once_leaving_only_a_staging_folder() {
    use std::io::BufRead;
    let dir = tempfile::tempdir().expect("tempdir");
    let ex = hour_long_examples(dir.path());
    let out = dir.path().join("out");
    // One thread profiling four chips: the first Ctrl-C waits for the chip being profiled.
    let mut child = spawn(&[
        "suite",
        "--chips",
        "1..=4",
        "--jobs",
        "1",
        "--examples",
        s(&ex),
        "--out",
        s(&out),
    ]);
    wait_for_staging(&mut child, dir.path(), "out");
    signal(&child, "-INT");
    // The second Ctrl-C only once the first was handled (two pending SIGINTs are one), while
    // the first chip is still being profiled.
    let mut lines = std::io::BufReader::new(child.stderr.take().expect("stderr")).lines();
    let mut err = String::new();
    for line in lines.by_ref() {
        let line = line.expect("stderr line");
        err.push_str(&line);
        err.push('\n');
        if line.contains("stopping at the next slice") {
            break;
        }
    }
    signal(&child, "-INT");
    for line in lines.map_while(Result::ok) {
        err.push_str(&line);
        err.push('\n');
    }
    let status = child.wait().expect("wait");
    assert_eq!(status.code(), Some(130), "{err}");
    assert!(!err.contains("no results"), "exited at once: {err}");
    assert!(!out.exists());
    assert_eq!(hidden_named(dir.path(), ".out.snn-staging-").len(), 1);
    // The next run into that folder removes it.
    let img = image(dir.path());
    let short = experiment(dir.path(), "short.toml", "1 s");
    assert_eq!(run(&img, &short, &out, &[]).0, 0);
    assert!(hidden_named(dir.path(), ".out.snn-").is_empty());
    verify_manifest(&out, "summary.json");
}
