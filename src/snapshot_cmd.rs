//! `snn snapshot`: snapshot tests of placements (docs/snapshots.md). Every `.snn` under the
//! given paths is compiled and its snapshot text (`snn_rolls::snapshot`) compared with
//! `snapshots/NAME.snap` beside it; `--update` writes them, `--prune` removes orphans, and a
//! differing or missing snapshot leaves `NAME.snap.new` for `--accept` / `--reject`, as insta
//! does. Also `snn diff` of sources and snapshots, in logical terms.

use std::fs;
use std::path::{Path, PathBuf};

use snn_rolls::snapshot::{self as snap, ProfileOrigin, SNAPSHOT_FORMAT};

use crate::image_cmds::Placement;
use crate::pipeline::{self, Failure};
use crate::project::{Finder, Found, ProfileRef, Settings};

/// What `snn snapshot` does with the snapshots.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Compare; leave `.snap.new` for each differing or missing one (unless `no_pending`).
    Check,
    /// Write every snapshot that differs or is missing.
    Update,
    /// Move every pending `.snap.new` over its `.snap`.
    Accept,
    /// Remove every pending `.snap.new`.
    Reject,
}

/// Options of `snn snapshot`.
pub struct SnapshotArgs<'a> {
    /// Files and folders to search for `.snn` programs.
    pub paths: &'a [PathBuf],
    /// Settings from the command line (override `snn.toml`).
    pub flags: Settings,
    /// What to do.
    pub mode: Mode,
    /// With [`Mode::Update`]: also remove snapshots whose program is gone.
    pub prune: bool,
    /// With [`Mode::Check`]: never write `.snap.new` files.
    pub no_pending: bool,
}

impl Mode {
    /// The mode the flags ask for (clap refuses conflicting ones).
    pub fn from_flags(update: bool, accept: bool, reject: bool) -> Mode {
        match (update, accept, reject) {
            (true, _, _) => Mode::Update,
            (_, true, _) => Mode::Accept,
            (_, _, true) => Mode::Reject,
            _ => Mode::Check,
        }
    }
}

/// The compile settings `snn snapshot` and `snn diff` take on the command line; each one set
/// overrides `snn.toml`.
#[derive(clap::Args, Debug, Clone)]
pub struct SettingsFlags {
    /// Measured mismatch profile (default: `snn.toml`'s, else an ideal chip).
    #[arg(long)]
    pub profile: Option<PathBuf>,
    /// Placement seed (default: `snn.toml`'s, else 0).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Placement strategy (default: `snn.toml`'s, else mismatch).
    #[arg(long, value_enum)]
    pub placement: Option<Placement>,
}

impl From<SettingsFlags> for Settings {
    fn from(f: SettingsFlags) -> Self {
        Settings {
            profile: f.profile.map(|path| ProfileRef { path, at: None }),
            seed: f.seed,
            placement: f.placement,
            skip: false,
        }
    }
}

/// Folders deeper than this below a given path are not searched (a guard, far above real trees).
const MAX_DEPTH: usize = 64;

/// The programs under `paths` (sorted, each once) and the folders searched (for pruning and
/// accepting); unreadable paths are reported in `errors`.
#[derive(Default)]
struct Walk {
    programs: Vec<PathBuf>,
    folders: Vec<PathBuf>,
    errors: Vec<String>,
    seen: Vec<PathBuf>,
}

impl Walk {
    fn add(&mut self, path: &Path) {
        match fs::metadata(path) {
            Ok(m) if m.is_dir() => self.dir(path, 0),
            Ok(_) => {
                if path.extension().is_some_and(|x| x == "snn") {
                    self.program(path);
                } else {
                    self.errors.push(format!(
                        "error: {}: not a `.snn` program or a folder\n",
                        path.display()
                    ));
                }
            }
            Err(e) => self
                .errors
                .push(format!("error: {}: cannot read: {e}\n", path.display())),
        }
    }

    fn program(&mut self, path: &Path) {
        if !self
            .programs
            .iter()
            .any(|p| crate::fsio::same_file(p, path))
        {
            self.programs.push(path.to_path_buf());
        }
    }

    fn dir(&mut self, dir: &Path, depth: usize) {
        // A folder reached twice (a symbolic link loop, or two paths naming one tree) once.
        let Ok(real) = fs::canonicalize(dir) else {
            self.errors
                .push(format!("error: {}: cannot read folder\n", dir.display()));
            return;
        };
        if self.seen.contains(&real) {
            return;
        }
        self.seen.push(real);
        if depth > MAX_DEPTH {
            self.errors.push(format!(
                "error: {}: more than {MAX_DEPTH} folders deep, not searched\n",
                dir.display()
            ));
            return;
        }
        let entries = match fs::read_dir(dir) {
            Ok(r) => r,
            Err(e) => {
                self.errors
                    .push(format!("error: {}: cannot read: {e}\n", dir.display()));
                return;
            }
        };
        self.folders.push(dir.to_path_buf());
        let mut names: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
        names.sort();
        for p in names {
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
            let name = name.as_deref().unwrap_or("");
            match fs::metadata(&p) {
                // Snapshots, hidden folders (`.git`) and build caches (`target/` carries a
                // CACHEDIR.TAG) hold no programs under test.
                Ok(m) if m.is_dir() && searched(name, &p) => self.dir(&p, depth + 1),
                Ok(m) if m.is_dir() => {}
                Ok(_) if name.ends_with(".snn") => self.program(&p),
                Err(e) if name.ends_with(".snn") => self
                    .errors
                    .push(format!("error: {}: cannot read: {e}\n", p.display())),
                _ => {}
            }
        }
    }
}

/// Whether a folder found while walking is searched for programs.
fn searched(name: &str, path: &Path) -> bool {
    name != "snapshots" && !name.starts_with('.') && !path.join("CACHEDIR.TAG").exists()
}

/// `dir/snapshots/STEM.snap` of program `path`.
pub fn snapshot_path(path: &Path) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.parent()
        .unwrap_or(Path::new(""))
        .join("snapshots")
        .join(format!("{stem}.snap"))
}

fn pending_path(snap: &Path) -> PathBuf {
    let mut s = snap.as_os_str().to_owned();
    s.push(".new");
    PathBuf::from(s)
}

/// Whether insta's "auto" rule says not to write pending files: on CI (`CI` set and not
/// `0`/`false`), where nobody would review them.
fn on_ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "0" && v != "false")
}

/// The settings of `program`: `snn.toml`'s with the flags on top. `Err` if its `snn.toml` is
/// broken (the message, and whether it is new).
fn settings_of(finder: &mut Finder, program: &Path, flags: &Settings) -> Result<Settings, String> {
    match finder.find(program) {
        Found::None => Ok(flags.clone()),
        Found::Project(p) => Ok(p.settings_for(program).overridden_by(flags)),
        Found::Broken(msg, first) => Err(if first { msg } else { String::new() }),
    }
}

/// Compiles `program` under `s` and returns its snapshot text.
pub fn snapshot_of(program: &Path, s: &Settings) -> Result<String, Failure> {
    let src = pipeline::read_source(program)?;
    let (profile, origin) = match &s.profile {
        None => (pipeline::load_profile(None)?, ProfileOrigin::ideal()),
        Some(ProfileRef { path, at }) => {
            let text = pipeline::read_source(path).map_err(|mut f| {
                if let Some(at) = at {
                    f.report = format!("{at}: the profile named here cannot be read\n{}", f.report);
                }
                f
            })?;
            let profile = pipeline::load_profile(Some(path))?;
            let name = path
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
            (profile, ProfileOrigin::file(name, text.as_bytes()))
        }
    };
    let strategy = s.placement.unwrap_or(Placement::Mismatch).into();
    let built = pipeline::build(program, &src, profile, strategy, s.seed.unwrap_or(0))?;
    Ok(snap::snapshot_text(
        &built.compiled,
        &built.image,
        &built.profile,
        &origin,
    ))
}

/// A unified diff of the stored snapshot `old` against the new text, for stderr.
fn unified(old: &str, new: &str, old_name: &str, new_name: &str) -> String {
    similar::TextDiff::from_lines(old, new)
        .unified_diff()
        .context_radius(3)
        .header(old_name, new_name)
        .to_string()
}

/// Counts for the summary line.
#[derive(Default)]
struct Tally {
    passed: usize,
    failed: usize,
    updated: usize,
    pending: usize,
    pruned: usize,
    skipped: usize,
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    crate::fsio::write_atomic(path, text.as_bytes()).map_err(|e| format!("error: {e}\n"))
}

fn remove(path: &Path) -> Result<bool, String> {
    match fs::remove_file(path) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
        Err(e) => Err(format!("error: {}: cannot remove: {e}\n", path.display())),
    }
}

/// One program in check or update mode; adds to `t` and prints its report on stderr.
fn one(program: &Path, text: &str, a: &SnapshotArgs<'_>, t: &mut Tally) -> Result<(), String> {
    let path = snapshot_path(program);
    let pending = pending_path(&path);
    let old = match fs::metadata(&path) {
        Ok(_) => Some(
            crate::limits::read_text(&path)
                .map_err(|e| format!("error: {e}\n"))
                .map(|b| String::from_utf8_lossy(&b).into_owned())?,
        ),
        Err(_) => None,
    };
    let same = old.as_deref().is_some_and(|o| snap::same_snapshot(o, text));
    if same {
        t.passed += 1;
        // A pending file left by an earlier failure is stale once the program matches.
        remove(&pending)?;
        return Ok(());
    }
    if a.mode == Mode::Update {
        write(&path, text)?;
        remove(&pending)?;
        t.updated += 1;
        eprintln!("updated {}", path.display());
        return Ok(());
    }
    t.failed += 1;
    match old.as_deref().map(|o| (o, snap::format_of(o))) {
        None => eprintln!(
            "{}: no snapshot {} (run `snn snapshot --update`)",
            program.display(),
            path.display()
        ),
        Some((_, f)) if f != Some(SNAPSHOT_FORMAT) => {
            let was = f.map_or_else(|| "unknown".into(), |v| v.to_string());
            eprintln!(
                "{}: format changed ({} has snapshot format {was}, this snn writes \
                 {SNAPSHOT_FORMAT}); run `snn snapshot --update`",
                program.display(),
                path.display()
            );
            // Not a change of the program: no pending file to review.
            return Ok(());
        }
        Some((o, _)) => {
            eprintln!("{}: snapshot differs", program.display());
            eprint!(
                "{}",
                unified(
                    o,
                    text,
                    &path.display().to_string(),
                    &format!("{} (now)", program.display())
                )
            );
        }
    }
    if !a.no_pending && !on_ci() {
        write(&pending, text)?;
        t.pending += 1;
        eprintln!(
            "wrote {} (`snn snapshot --accept` to keep it)",
            pending.display()
        );
    }
    Ok(())
}

/// Snapshot files in `folder/snapshots/` whose program is gone: `(path, stem)` of every
/// `.snap` and `.snap.new` without a `STEM.snn` in `folder`.
fn orphans(folder: &Path) -> Vec<PathBuf> {
    let Ok(entries) = fs::read_dir(folder.join("snapshots")) else {
        return Vec::new();
    };
    let mut out: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().map(|n| n.to_string_lossy().into_owned());
            let name = name.unwrap_or_default();
            let stem = name
                .strip_suffix(".snap.new")
                .or_else(|| name.strip_suffix(".snap"));
            stem.is_some_and(|s| !folder.join(format!("{s}.snn")).is_file())
        })
        .collect();
    out.sort();
    out
}

/// The pending files to accept or reject: each program's, and every `.snap.new` in a searched
/// folder's `snapshots/`.
fn pendings(walk: &Walk) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = walk
        .programs
        .iter()
        .map(|p| pending_path(&snapshot_path(p)))
        .filter(|p| p.is_file())
        .collect();
    for f in &walk.folders {
        if let Ok(entries) = fs::read_dir(f.join("snapshots")) {
            for p in entries.filter_map(|e| e.ok().map(|e| e.path())) {
                if p.to_string_lossy().ends_with(".snap.new") && !out.contains(&p) {
                    out.push(p);
                }
            }
        }
    }
    out.sort();
    out
}

fn resolve(walk: &Walk, accept: bool) -> i32 {
    let mut code = 0;
    let mut n = 0;
    for p in pendings(walk) {
        let r = if accept {
            let target = PathBuf::from(p.to_string_lossy().trim_end_matches(".new"));
            fs::rename(&p, &target)
                .map_err(|e| format!("error: {}: cannot accept: {e}\n", p.display()))
        } else {
            remove(&p).map(|_| ())
        };
        match r {
            Ok(()) => {
                n += 1;
                eprintln!(
                    "{} {}",
                    if accept { "accepted" } else { "rejected" },
                    p.display()
                );
            }
            Err(e) => {
                eprint!("{e}");
                code = 1;
            }
        }
    }
    outln!("{n} {}", if accept { "accepted" } else { "rejected" });
    code
}

/// Runs `snn snapshot`; returns the exit code (0 all match, 1 any differs, is missing or fails).
pub fn snapshot(a: &SnapshotArgs<'_>) -> i32 {
    let mut walk = Walk::default();
    for p in a.paths {
        walk.add(p);
    }
    for e in &walk.errors {
        eprint!("{e}");
    }
    let walk_failed = !walk.errors.is_empty();
    if matches!(a.mode, Mode::Accept | Mode::Reject) {
        let code = resolve(&walk, a.mode == Mode::Accept);
        return if walk_failed { 1 } else { code };
    }
    if walk.programs.is_empty() && !walk_failed {
        // A CI job pointed at the wrong folder must not pass by checking nothing.
        eprintln!("error: no `.snn` program under the given paths");
        return 1;
    }
    let mut finder = Finder::default();
    let mut t = Tally::default();
    let mut errors = 0;
    for program in &walk.programs {
        let result = settings_of(&mut finder, program, &a.flags);
        if result.as_ref().is_ok_and(|s| s.skip) {
            t.skipped += 1;
            continue;
        }
        let result = result
            .and_then(|s| snapshot_of(program, &s).map_err(|f| f.report))
            .and_then(|text| one(program, &text, a, &mut t));
        if let Err(report) = result {
            eprint!("{report}");
            t.failed += 1;
            errors += 1;
        }
    }
    for folder in &walk.folders {
        for o in orphans(folder) {
            if a.mode == Mode::Update && a.prune {
                match remove(&o) {
                    Ok(_) => {
                        t.pruned += 1;
                        eprintln!("removed {}", o.display());
                    }
                    Err(e) => {
                        eprint!("{e}");
                        errors += 1;
                    }
                }
            } else {
                eprintln!(
                    "note: {} has no program (remove it with `snn snapshot --update --prune`)",
                    o.display()
                );
            }
        }
    }
    let mut summary = format!("{} passed, {} failed", t.passed, t.failed);
    for (n, what) in [
        (t.updated, "updated"),
        (t.pending, "pending"),
        (t.pruned, "pruned"),
        (t.skipped, "skipped"),
    ] {
        if n > 0 {
            summary.push_str(&format!(", {n} {what}"));
        }
    }
    outln!("{summary}");
    let failed = match a.mode {
        Mode::Update => errors > 0,
        _ => t.failed > 0,
    };
    i32::from(failed || walk_failed)
}

/// What `snn diff` compares: images, or anything with a snapshot text.
enum Side {
    Image(PathBuf),
    Text(String),
}

/// Options of `snn diff`.
pub struct DiffArgs<'a> {
    /// The old input.
    pub a: &'a Path,
    /// The new input.
    pub b: &'a Path,
    /// Settings for a `.snn` input, from the command line (override `snn.toml`).
    pub flags: Settings,
}

fn side(path: &Path, flags: &Settings, finder: &mut Finder) -> Result<Side, Failure> {
    match path.extension().and_then(|x| x.to_str()) {
        Some("snn") => {
            let s =
                settings_of(finder, path, flags).map_err(|report| Failure { report, code: 1 })?;
            snapshot_of(path, &s).map(Side::Text)
        }
        Some("snap" | "new") => {
            let bytes = crate::limits::read_text(path).map_err(|e| Failure::msg(e.to_string()))?;
            let text = String::from_utf8_lossy(&bytes).into_owned();
            if snap::format_of(&text).is_none() {
                return Err(Failure::msg(format!(
                    "{}: not a placement snapshot (no `{}` header)",
                    path.display(),
                    snap::SNAPSHOT_TITLE
                )));
            }
            Ok(Side::Text(text))
        }
        _ => Ok(Side::Image(path.to_path_buf())),
    }
}

/// Runs `snn diff A B`: two images as before; sources (`.snn`) and snapshots (`.snap`) in
/// logical terms. 0 if equal, 1 if they differ or cannot be read, 2 for an image against a
/// source or snapshot.
pub fn diff(a: &DiffArgs<'_>) -> i32 {
    let mut finder = Finder::default();
    let sides = side(a.a, &a.flags, &mut finder)
        .and_then(|x| side(a.b, &a.flags, &mut finder).map(|y| (x, y)));
    let (x, y) = match sides {
        Ok(s) => s,
        Err(f) => {
            eprint!("{}", f.report);
            return f.code;
        }
    };
    match (x, y) {
        (Side::Image(x), Side::Image(y)) => crate::image_cmds::diff(&x, &y),
        (Side::Text(x), Side::Text(y)) => {
            if snap::format_of(&x) != snap::format_of(&y) {
                eprintln!(
                    "error: the two snapshots have different formats ({:?} and {:?}); \
                     run `snn snapshot --update` first",
                    snap::format_of(&x),
                    snap::format_of(&y)
                );
                return 1;
            }
            let changes = snap::diff(&x, &y);
            if changes.is_empty() {
                outln!("placements are identical");
                0
            } else {
                for c in &changes {
                    outln!("{c}");
                }
                1
            }
        }
        _ => {
            eprintln!(
                "error: cannot compare an image with a source or snapshot: compare two images, \
                 or sources and snapshots"
            );
            crate::cli::EXIT_USAGE
        }
    }
}
