//! The `snn` command line: argument parsing, files, rendering diagnostics, progress.
//! All logic lives in the library crates; this crate only does I/O at the edges.
#![allow(clippy::print_stdout, clippy::print_stderr)]

/// `print!` to standard output through [`stdout_write`]: a reader that closed the pipe
/// (`snn inspect x.rolls | head`) does not make the command panic.
macro_rules! out {
    ($($t:tt)*) => { $crate::stdout_write(format_args!($($t)*), false) };
}

/// `println!` through [`stdout_write`].
macro_rules! outln {
    () => { $crate::stdout_write(format_args!(""), true) };
    ($($t:tt)*) => { $crate::stdout_write(format_args!($($t)*), true) };
}

/// Set once standard output's reader has gone: later output is dropped.
static STDOUT_GONE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Writes to standard output. `println!` panics when the reader has closed the pipe (`| head`);
/// here the rest of the output is dropped instead and the command goes on, so a run still
/// writes its output files and exits with its own status. Any other write error is reported
/// once on standard error, and output stops.
pub fn stdout_write(args: std::fmt::Arguments<'_>, newline: bool) {
    use std::io::Write;
    use std::sync::atomic::Ordering;
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut o = std::io::stdout().lock();
    let r = o
        .write_fmt(args)
        .and_then(|()| if newline { o.write_all(b"\n") } else { Ok(()) });
    if let Err(e) = r {
        STDOUT_GONE.store(true, Ordering::Relaxed);
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            eprintln!("error: cannot write to standard output: {e}");
        }
    }
}

pub mod cli;
pub mod fsio;
pub mod image_cmds;
pub mod limits;
pub mod outdir;
pub mod pipeline;
pub mod project;
pub mod render;
pub mod run_cmds;
pub mod snapshot_cmd;
pub mod source_cmds;
pub mod suite_cmd;
