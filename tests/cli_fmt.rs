//! End-to-end tests of `snn fmt`: printing one file, `--check` (list, write nothing) and
//! `--write` (rewrite in place, atomically, only the files that change), and bad input that is
//! reported located and never written.

mod common;

use common::{s, snn};

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

const MESSY: &str = "examples/tutorial/01_messy.snn";
const CLEAN: &str = "examples/tutorial/01_drive.snn";
const BROKEN: &str = "tests/corpus/syntax/err/missing_weight.snn";

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).expect("read")
}

fn root(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// A temporary folder with copies of the messy, clean and broken files.
fn copies() -> (tempfile::TempDir, [PathBuf; 3]) {
    let dir = tempfile::tempdir().expect("tempdir");
    let files = [MESSY, CLEAN, BROKEN].map(|f| {
        let to = dir
            .path()
            .join(Path::new(f).file_name().expect("a file name"));
        std::fs::copy(root(f), &to).expect("copy");
        to
    });
    (dir, files)
}

#[test]
fn fmt_prints_the_canonical_form_of_one_file() {
    let (code, out, _) = snn(&["fmt", "examples/controller.snn"]);
    assert_eq!(code, 0);
    assert_eq!(out, read(&root("examples/controller.snn")));
    let (code, out, _) = snn(&["fmt", MESSY]);
    assert_eq!(code, 0);
    assert_eq!(out, read(&root(CLEAN)));
    // Printing several files would run them together: a usage error.
    let (code, out, err) = snn(&["fmt", MESSY, CLEAN]);
    assert_eq!(code, 2);
    assert!(out.is_empty() && err.contains("`--write`"), "{err}");
}

#[test]
fn check_lists_the_files_to_reformat_and_writes_nothing() {
    let (_dir, [messy, clean, broken]) = copies();
    let before = read(&messy);
    let (code, out, err) = snn(&["fmt", "--check", s(&clean)]);
    assert_eq!((code, out.as_str(), err.as_str()), (0, "", ""));
    let (code, out, err) = snn(&["fmt", "--check", s(&clean), s(&messy)]);
    assert_eq!(code, 1);
    assert!(out.is_empty(), "{out}");
    assert_eq!(
        err,
        format!(
            "{}: not in canonical formatting (run `snn fmt --write`)\n",
            messy.display()
        )
    );
    assert_eq!(read(&messy), before, "--check never writes");
    // A file that does not parse: located diagnostic, exit 1, the others still listed.
    let (code, _, err) = snn(&["fmt", "--check", s(&broken), s(&messy)]);
    assert_eq!(code, 1);
    assert!(err.contains("missing_weight.snn:4:"), "{err}");
    assert!(err.contains("01_messy.snn: not in canonical"), "{err}");
    // `--check` and `--write` together make no sense.
    assert_eq!(snn(&["fmt", "--check", "--write", s(&messy)]).0, 2);
}

#[test]
fn write_rewrites_only_the_files_that_change_and_says_which() {
    let (_dir, [messy, clean, _]) = copies();
    let clean_inode = std::fs::metadata(&clean).expect("meta").ino();
    let (code, out, err) = snn(&["fmt", "--write", s(&messy), s(&clean)]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(out, format!("reformatted {}\n", messy.display()));
    assert_eq!(err, "1 reformatted, 1 left unchanged\n");
    assert_eq!(read(&messy), read(&root(CLEAN)), "now canonical");
    // The canonical file was not touched: same inode (a rewrite renames a new file over it).
    assert_eq!(std::fs::metadata(&clean).expect("meta").ino(), clean_inode);
    // Formatting is idempotent: a second run changes nothing.
    let (code, out, _) = snn(&["fmt", "--write", s(&messy)]);
    assert_eq!((code, out.as_str()), (0, ""));
    assert_eq!(snn(&["fmt", "--check", s(&messy)]).0, 0);
    let names = common::names(messy.parent().expect("folder"));
    assert_eq!(names.len(), 3, "no temporary left: {names:?}");
}

#[test]
fn write_never_touches_a_file_that_does_not_parse() {
    let (_dir, [messy, _, broken]) = copies();
    let before = std::fs::read(&broken).expect("read");
    let inode = std::fs::metadata(&broken).expect("meta").ino();
    let (code, out, err) = snn(&["fmt", "--write", s(&broken), s(&messy)]);
    assert_eq!(code, 1);
    assert!(err.contains("missing_weight.snn:4:"), "located: {err}");
    assert_eq!(std::fs::read(&broken).expect("read"), before);
    assert_eq!(std::fs::metadata(&broken).expect("meta").ino(), inode);
    // The good file is still formatted.
    assert_eq!(out, format!("reformatted {}\n", messy.display()));
    // An unreadable file is exit 2.
    assert_eq!(snn(&["fmt", "--write", "no/such/file.snn"]).0, 1);
}
