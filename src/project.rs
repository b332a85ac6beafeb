//! `snn.toml`: a project's settings for `snn snapshot` and `snn diff`, found by walking up from
//! each program's folder to the filesystem root; the nearest file wins (as rustfmt finds its
//! configuration). It names the profile, seed and placement strategy for the programs below
//! it, with per-program overrides:
//!
//! ```toml
//! [snapshot]
//! profile = "profiles/chip1.toml"   # relative to this snn.toml
//! seed = 0
//! placement = "mismatch"            # or "naive"
//!
//! [[snapshot.program]]
//! path = "tutorial/04_learn.snn"    # relative to this snn.toml
//! seed = 3
//!
//! [[snapshot.program]]
//! path = "tutorial/01_mistakes.snn"
//! skip = true                       # not snapshot-tested
//! ```
//!
//! Flags on the command line override the file. Errors are reported as `file:line:col`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::image_cmds::Placement;

/// The name of the project file.
pub const FILE_NAME: &str = "snn.toml";

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct FileToml {
    #[serde(default)]
    snapshot: SectionToml,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct SectionToml {
    profile: Option<toml::Spanned<String>>,
    seed: Option<u64>,
    placement: Option<PlacementToml>,
    #[serde(default)]
    program: Vec<ProgramToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProgramToml {
    path: toml::Spanned<String>,
    profile: Option<toml::Spanned<String>>,
    seed: Option<u64>,
    placement: Option<PlacementToml>,
    #[serde(default)]
    skip: bool,
}

#[derive(Deserialize, Clone, Copy)]
#[serde(rename_all = "lowercase")]
enum PlacementToml {
    Mismatch,
    Naive,
}

impl From<PlacementToml> for Placement {
    fn from(p: PlacementToml) -> Self {
        match p {
            PlacementToml::Mismatch => Placement::Mismatch,
            PlacementToml::Naive => Placement::Naive,
        }
    }
}

/// A profile named in a project file: the path resolved against the file's folder, and where
/// in the file it was written (for a located error if it cannot be read).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ProfileRef {
    /// The profile's path.
    pub path: PathBuf,
    /// `snn.toml:line:col` of the setting, or `None` for a command-line flag.
    pub at: Option<String>,
}

/// Settings of one program (unset fields take the command's defaults).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Settings {
    /// The profile to place with; `None`: the ideal chip.
    pub profile: Option<ProfileRef>,
    /// Placement seed.
    pub seed: Option<u64>,
    /// Placement strategy.
    pub placement: Option<Placement>,
    /// Not snapshot-tested (a program that is meant not to compile, say).
    pub skip: bool,
}

impl Settings {
    /// `self` with every field set in `over` replaced.
    pub fn overridden_by(&self, over: &Settings) -> Settings {
        Settings {
            profile: over.profile.clone().or_else(|| self.profile.clone()),
            seed: over.seed.or(self.seed),
            placement: over.placement.or(self.placement),
            skip: over.skip || self.skip,
        }
    }
}

/// A parsed project file.
#[derive(Debug)]
pub struct Project {
    /// Where the file is.
    pub file: PathBuf,
    folder: Settings,
    programs: Vec<(PathBuf, Settings)>,
}

/// `path:line:col` of byte `at` of `src`.
fn located(path: &Path, src: &str, at: usize) -> String {
    let (line, col) = snn_lang::line_col(src, at.min(src.len()));
    format!("{}:{line}:{col}", path.display())
}

impl Project {
    /// Parses the project file `file` with content `src`; an error is one line
    /// `file:line:col: error: message`.
    pub fn parse(file: &Path, src: &str) -> Result<Project, String> {
        let parsed: FileToml = toml::from_str(src).map_err(|e| {
            let at = e.span().map_or(0, |s| s.start);
            format!(
                "{}: error: {}\n",
                located(file, src, at),
                e.message().trim_end()
            )
        })?;
        let dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let profile = |p: &Option<toml::Spanned<String>>| {
            p.as_ref().map(|s| ProfileRef {
                path: dir.join(s.get_ref()),
                at: Some(located(file, src, s.span().start)),
            })
        };
        let s = &parsed.snapshot;
        let folder = Settings {
            profile: profile(&s.profile),
            seed: s.seed,
            placement: s.placement.map(Into::into),
            skip: false,
        };
        let programs = s
            .program
            .iter()
            .map(|p| {
                (
                    dir.join(p.path.get_ref()),
                    Settings {
                        profile: profile(&p.profile),
                        seed: p.seed,
                        placement: p.placement.map(Into::into),
                        skip: p.skip,
                    },
                )
            })
            .collect();
        Ok(Project {
            file: file.to_path_buf(),
            folder,
            programs,
        })
    }

    /// The settings of `program`: the folder's, with a matching `[[snapshot.program]]` entry's
    /// on top.
    pub fn settings_for(&self, program: &Path) -> Settings {
        let entry = self
            .programs
            .iter()
            .find(|(p, _)| crate::fsio::same_file(p, program));
        match entry {
            Some((_, s)) => self.folder.overridden_by(s),
            None => self.folder.clone(),
        }
    }
}

/// Finds and parses the nearest project file above programs, caching by folder.
#[derive(Default)]
pub struct Finder {
    by_dir: BTreeMap<PathBuf, Option<PathBuf>>,
    parsed: BTreeMap<PathBuf, Result<std::rc::Rc<Project>, String>>,
}

/// The settings found for one program.
pub enum Found {
    /// No project file above the program.
    None,
    /// The project file that applies.
    Project(std::rc::Rc<Project>),
    /// The project file that applies is broken: the located message, and whether this is the
    /// first program to meet it (so the message is printed once).
    Broken(String, bool),
}

impl Finder {
    /// The project file that applies to `program` (a `.snn` file).
    pub fn find(&mut self, program: &Path) -> Found {
        let Some(file) = self.nearest(program) else {
            return Found::None;
        };
        let first = !self.parsed.contains_key(&file);
        let parsed = self.parsed.entry(file.clone()).or_insert_with(|| {
            let bytes = crate::limits::read_text(&file).map_err(|e| format!("error: {e}\n"))?;
            let src = String::from_utf8(bytes)
                .map_err(|_| format!("error: {}: not valid UTF-8\n", file.display()))?;
            Project::parse(&file, &src).map(std::rc::Rc::new)
        });
        match parsed {
            Ok(p) => Found::Project(p.clone()),
            Err(e) => Found::Broken(e.clone(), first),
        }
    }

    /// The nearest `snn.toml` in the program's folder or above it.
    fn nearest(&mut self, program: &Path) -> Option<PathBuf> {
        // Absolute, so that walking up reaches the root even from a relative path.
        let abs = std::path::absolute(program).ok()?;
        let mut dir = abs.parent()?.to_path_buf();
        let mut seen = Vec::new();
        let found = loop {
            if let Some(known) = self.by_dir.get(&dir) {
                break known.clone();
            }
            seen.push(dir.clone());
            let candidate = dir.join(FILE_NAME);
            if candidate.is_file() {
                break Some(relative_to_cwd(&candidate));
            }
            if !dir.pop() {
                break None;
            }
        };
        for d in seen {
            self.by_dir.insert(d, found.clone());
        }
        found
    }
}

/// `path` relative to the working folder when it lies below it (shorter messages).
fn relative_to_cwd(path: &Path) -> PathBuf {
    std::env::current_dir()
        .ok()
        .and_then(|cwd| path.strip_prefix(cwd).ok().map(Path::to_path_buf))
        .unwrap_or_else(|| path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folder_settings_and_a_program_override() {
        let src = "[snapshot]\nprofile = \"p/chip.toml\"\nseed = 2\n\n\
                   [[snapshot.program]]\npath = \"a.snn\"\nplacement = \"naive\"\n";
        let p = Project::parse(Path::new("proj/snn.toml"), src).unwrap();
        assert_eq!(p.folder.seed, Some(2));
        let prof = p.folder.profile.as_ref().unwrap();
        assert_eq!(prof.path, Path::new("proj/p/chip.toml"));
        assert_eq!(prof.at.as_deref(), Some("proj/snn.toml:2:11"));
        assert_eq!(p.programs[0].0, Path::new("proj/a.snn"));
        let merged = p.folder.overridden_by(&p.programs[0].1);
        assert_eq!(merged.placement, Some(Placement::Naive));
        assert_eq!(merged.seed, Some(2));
    }

    #[test]
    fn errors_are_located() {
        let e = Project::parse(Path::new("snn.toml"), "[snapshot]\nseed = \"x\"\n").unwrap_err();
        assert!(e.starts_with("snn.toml:2:8: error: "), "{e}");
        let e = Project::parse(Path::new("snn.toml"), "[snapshot]\nsead = 1\n").unwrap_err();
        assert!(
            e.starts_with("snn.toml:2:1: error: unknown field `sead`"),
            "{e}"
        );
        let e = Project::parse(Path::new("snn.toml"), "[snapshot]\nplacement = \"best\"\n")
            .unwrap_err();
        assert!(e.starts_with("snn.toml:2:13: error: "), "{e}");
    }
}
