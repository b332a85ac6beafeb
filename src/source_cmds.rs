//! `snn check` and `snn fmt`: the commands that read `.snn` source and write no image.
//!
//! `snn fmt` has three modes, like rustfmt and black: print the canonical form of one file
//! (the default), `--check` (list the files that are not canonical, write nothing) and
//! `--write` (rewrite in place the files that are not canonical). A file that does not parse
//! gets its located diagnostics and is never written, whatever the mode.

use std::path::{Path, PathBuf};

use crate::pipeline;
use crate::render::render_diagnostics;

/// What `snn fmt` does with the canonical form.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmtMode {
    /// Print it on standard output (one file only).
    Print,
    /// Compare it with the file: list the files that differ, write nothing.
    Check,
    /// Replace the files that differ with it, atomically.
    Write,
}

/// Reads a source file through [`pipeline::read_source`]: `Ok(text)`, or the exit code after
/// printing why not (2: cannot read, 1: not UTF-8).
fn read_source(path: &Path) -> Result<String, i32> {
    pipeline::read_source(path).map_err(|f| {
        eprint!("{}", f.report);
        f.code
    })
}

/// `snn check FILE...`: every check `snn compile` runs without `--profile`, no image written.
/// 0 if every file compiles, 1 if any has errors or cannot be read. Warnings (`W1032`) are
/// printed as `snn compile` prints them and leave the exit code alone.
pub fn check(files: &[PathBuf]) -> i32 {
    let mut worst = 0;
    for path in files {
        let name = path.display().to_string();
        let src = match read_source(path) {
            Ok(s) => s,
            Err(code) => {
                worst = worst.max(code);
                continue;
            }
        };
        match pipeline::check(&src) {
            Ok(c) => {
                if !c.warnings.is_empty() {
                    eprint!("{}", render_diagnostics(&name, &src, &c.warnings));
                }
                outln!("{name}: ok ({} neurons)", c.neurons);
            }
            Err(diags) => {
                eprint!("{}", render_diagnostics(&name, &src, &diags));
                let n = diags.iter().filter(|d| d.is_error()).count();
                eprintln!("{name}: {n} error{}", if n == 1 { "" } else { "s" });
                worst = worst.max(1);
            }
        }
    }
    worst
}

/// What happened to one file under `snn fmt`.
enum Outcome {
    /// Already canonical (nothing printed for `--check` and `--write`).
    Canonical,
    /// Not canonical: listed (`--check`) or rewritten (`--write`).
    Changed,
    /// Could not be formatted or written; the exit code it calls for.
    Failed(i32),
}

/// `snn fmt FILE... [--check | --write]`.
///
/// Exit codes: 0 when every file is (now) canonical, or was printed; 1 when `--check` found a
/// file to reformat, a file cannot be read or does not parse, or a rewrite failed; 2 (a wrong
/// command line) for several files without `--check`/`--write`. Every file is handled even if
/// an earlier one failed.
pub fn fmt(files: &[PathBuf], mode: FmtMode) -> i32 {
    if mode == FmtMode::Print && files.len() != 1 {
        eprintln!(
            "error: `snn fmt` prints one file; give `--write` to format {} files in place or \
             `--check` to list the ones that are not canonical",
            files.len()
        );
        return crate::cli::EXIT_USAGE;
    }
    let mut worst = 0;
    let mut changed = 0;
    for path in files {
        match fmt_one(path, mode) {
            Outcome::Canonical => {}
            Outcome::Changed => {
                changed += 1;
                if mode == FmtMode::Check {
                    worst = worst.max(1);
                }
            }
            Outcome::Failed(code) => worst = worst.max(code),
        }
    }
    if mode == FmtMode::Write && files.len() > 1 {
        let left = files.len() - changed;
        eprintln!("{changed} reformatted, {left} left unchanged");
    }
    worst
}

fn fmt_one(path: &Path, mode: FmtMode) -> Outcome {
    let src = match read_source(path) {
        Ok(s) => s,
        Err(code) => return Outcome::Failed(code),
    };
    let text = match snn_lang::format_source(&src) {
        Ok(text) => text,
        Err(diags) => {
            // Never write a file that does not parse: its text is not ours to guess.
            eprint!(
                "{}",
                render_diagnostics(&path.display().to_string(), &src, &diags)
            );
            return Outcome::Failed(1);
        }
    };
    match mode {
        FmtMode::Print => {
            out!("{text}");
            Outcome::Canonical
        }
        _ if text == src => Outcome::Canonical,
        FmtMode::Check => {
            eprintln!(
                "{}: not in canonical formatting (run `snn fmt --write`)",
                path.display()
            );
            Outcome::Changed
        }
        FmtMode::Write => match crate::fsio::replace_atomic(path, text.as_bytes()) {
            Ok(()) => {
                outln!("reformatted {}", path.display());
                Outcome::Changed
            }
            Err(e) => {
                eprintln!("error: {e}");
                Outcome::Failed(1)
            }
        },
    }
}
