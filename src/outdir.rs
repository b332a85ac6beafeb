//! Output folders (`snn run`, `snn demo` and `snn suite` with `--out DIR`): always complete and
//! from one run.
//!
//! A run is written into a hidden staging folder next to `DIR` (same filesystem), then moved
//! into place by rename; a previous run in `DIR` is first moved aside and deleted after the new
//! one is in, so `DIR` never holds a mix of two runs or a half-written one. Each folder carries a
//! manifest (every file with its size and blake3 checksum) in its `summary.json` (`snn run`),
//! `manifest.json` (`snn demo`) or `suite.json` (`snn suite`); the manifest is also how a
//! previous snn output folder is recognised. Nothing else is ever replaced: an existing folder
//! that is neither empty nor an snn output folder is refused before anything is simulated.

use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};

use crate::fsio::FileError;

/// The files that can carry a folder's manifest (`snn run`, `snn demo`, `snn suite`).
pub const MANIFEST_FILES: [&str; 3] = ["summary.json", "manifest.json", "suite.json"];

fn err(path: &Path, message: impl Into<String>) -> FileError {
    FileError {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// A run's folder while it is being written: files go into [`Staging::path`], and
/// [`Staging::commit`] moves it into place. Dropped without a commit (an error, an abandoned
/// run), the staging folder is removed and `DIR` is untouched.
#[derive(Debug)]
pub struct Staging {
    /// Where the folder goes (absolute).
    target: PathBuf,
    /// Where it is written meanwhile: `.NAME.snn-staging-PID` next to the target.
    staging: PathBuf,
    committed: bool,
}

fn hidden(target: &Path, kind: &str) -> Option<(PathBuf, String)> {
    let parent = target.parent()?;
    let name = target.file_name()?.to_string_lossy();
    Some((parent.to_path_buf(), format!(".{name}.snn-{kind}-")))
}

/// Whether process `pid` is still running (Linux `/proc`; elsewhere every other process counts
/// as gone, so its leftovers are removed).
fn alive(pid: u32) -> bool {
    pid == std::process::id()
        || (Path::new("/proc/self").exists() && Path::new(&format!("/proc/{pid}")).exists())
}

/// Makes `out` absolute without requiring it to exist (its parent is created, as `mkdir -p`).
fn resolve(out: &Path) -> Result<PathBuf, FileError> {
    if fs::symlink_metadata(out).is_ok() {
        let meta = fs::metadata(out).map_err(|e| err(out, format!("cannot use: {e}")))?;
        if !meta.is_dir() {
            return Err(err(out, "is not a folder; refusing to replace it"));
        }
        return fs::canonicalize(out).map_err(|e| err(out, format!("cannot use: {e}")));
    }
    let name = out
        .file_name()
        .ok_or_else(|| err(out, "cannot be an output folder (no folder name)"))?;
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    crate::fsio::create_dir_all(parent)?;
    let parent = fs::canonicalize(parent).map_err(|e| err(parent, format!("cannot use: {e}")))?;
    Ok(parent.join(name))
}

/// Whether a file name is a temporary of an atomic write (`.NAME.tmp…`): a killed run's
/// leftover, not a user's file.
fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.contains(".tmp")
}

/// The files under `dir`, as `/`-separated relative paths, sorted.
fn files_under(dir: &Path) -> Result<Vec<String>, FileError> {
    fn walk(root: &Path, rel: &str, out: &mut Vec<String>) -> Result<(), FileError> {
        let here = if rel.is_empty() {
            root.to_path_buf()
        } else {
            root.join(rel)
        };
        let entries = fs::read_dir(&here).map_err(|e| err(&here, format!("cannot read: {e}")))?;
        for e in entries {
            let e = e.map_err(|e| err(&here, format!("cannot read: {e}")))?;
            let name = e.file_name().to_string_lossy().into_owned();
            let path = if rel.is_empty() {
                name
            } else {
                format!("{rel}/{name}")
            };
            let ft = e
                .file_type()
                .map_err(|x| err(&e.path(), format!("cannot read: {x}")))?;
            if ft.is_dir() {
                walk(root, &path, out)?;
            } else {
                out.push(path);
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, "", &mut out)?;
    out.sort();
    Ok(out)
}

/// The manifest of `dir`: every file under it except `skip` (the file that will carry the
/// manifest), with its size and blake3 checksum, sorted by path.
pub fn manifest(dir: &Path, skip: &str) -> Result<serde_json::Value, FileError> {
    let mut entries = Vec::new();
    for rel in files_under(dir)? {
        if rel == skip {
            continue;
        }
        let path = dir.join(&rel);
        let (bytes, hash) = checksum(&path)?;
        entries.push(serde_json::json!({ "path": rel, "bytes": bytes, "blake3": hash }));
    }
    Ok(serde_json::Value::Array(entries))
}

/// Size and hex blake3 digest of a file, read in pieces (traces can be large).
pub fn checksum(path: &Path) -> Result<(u64, String), FileError> {
    let mut f = fs::File::open(path).map_err(|e| err(path, format!("cannot read: {e}")))?;
    let mut hasher = blake3::Hasher::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut total = 0u64;
    loop {
        let n = f
            .read(&mut buf)
            .map_err(|e| err(path, format!("cannot read: {e}")))?;
        if n == 0 {
            break;
        }
        hasher.update(&buf[..n]);
        total += n as u64;
    }
    Ok((total, hasher.finalize().to_hex().to_string()))
}

/// Adds `"manifest": [...]` (every other file of `dir`) to `dir/summary.json`. The text is
/// extended rather than re-serialised, so the summary's own fields keep their order and form.
pub fn add_manifest_to_summary(dir: &Path) -> Result<(), FileError> {
    let path = dir.join("summary.json");
    let text = fs::read_to_string(&path).map_err(|e| err(&path, format!("cannot read: {e}")))?;
    let list = manifest(dir, "summary.json")?;
    let body = text
        .trim_end()
        .strip_suffix('}')
        .ok_or_else(|| err(&path, "is not a JSON object"))?
        .trim_end();
    let list_text = serde_json::to_string_pretty(&list)
        .map_err(|e| err(&path, format!("cannot write: {e}")))?
        .replace('\n', "\n  ");
    let sep = if body.ends_with('{') { "" } else { "," };
    let new = format!("{body}{sep}\n  \"manifest\": {list_text}\n}}");
    serde_json::from_str::<serde_json::Value>(&new)
        .map_err(|e| err(&path, format!("cannot add the manifest: {e}")))?;
    crate::fsio::write_atomic(&path, new.as_bytes())
}

/// Writes `dir/manifest.json`: `{"manifest": [...]}` over every file under `dir` (`snn demo`).
pub fn write_manifest_json(dir: &Path) -> Result<(), FileError> {
    let path = dir.join("manifest.json");
    let doc = serde_json::json!({ "manifest": manifest(dir, "manifest.json")? });
    let text =
        serde_json::to_string_pretty(&doc).map_err(|e| err(&path, format!("cannot write: {e}")))?;
    crate::fsio::write_atomic(&path, format!("{text}\n").as_bytes())
}

/// The paths listed by the manifest in `dir/file`, if that file has one.
fn listed(dir: &Path, file: &str) -> Option<Vec<String>> {
    let text = fs::read_to_string(dir.join(file)).ok()?;
    let doc: serde_json::Value = serde_json::from_str(&text).ok()?;
    doc.get("manifest")?
        .as_array()?
        .iter()
        .map(|e| e.get("path")?.as_str().map(str::to_string))
        .collect()
}

/// Why `dir` is not an snn output folder that may be replaced, if it is not: it must carry a
/// manifest and hold no file the manifest does not list (a temporary of a killed run aside),
/// so a user's file put into a run folder is never deleted with it.
fn foreign_reason(dir: &Path) -> Result<Option<String>, FileError> {
    let mut entries = fs::read_dir(dir).map_err(|e| err(dir, format!("cannot read: {e}")))?;
    if entries.next().is_none() {
        return Ok(None);
    }
    // The manifest first: a large foreign folder (`--out ~`) is refused without walking it.
    let Some((file, list)) = MANIFEST_FILES
        .iter()
        .find_map(|f| listed(dir, f).map(|l| (*f, l)))
    else {
        return Ok(Some(
            "is a folder that is not an snn output folder (no manifest in summary.json, \
             manifest.json or suite.json)"
                .into(),
        ));
    };
    let files = files_under(dir)?;
    let extra = files.iter().find(|rel| {
        let name = rel.rsplit('/').next().unwrap_or(rel);
        rel.as_str() != file && !list.contains(rel) && !is_temporary(name)
    });
    Ok(extra.map(|x| format!("holds `{x}`, which is not part of the snn output its {file} lists")))
}

/// Whether `file` lies inside folder `dir` (both absolute): by its canonical path, and by
/// its own name (a link in `dir` to a file elsewhere would go with the folder too).
fn inside(file: &Path, dir: &Path) -> bool {
    let real = fs::canonicalize(file).ok();
    let named = file
        .parent()
        .map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        })
        .and_then(|p| fs::canonicalize(p).ok())
        .zip(file.file_name())
        .map(|(p, n)| p.join(n));
    [real, named]
        .into_iter()
        .flatten()
        .any(|p| p.starts_with(dir))
}

impl Staging {
    /// Checks that `out` can take a run's folder and creates the staging folder, before
    /// anything is simulated. Refused: `out` is a file; an existing non-empty folder that is
    /// not an snn output folder; a folder holding one of `inputs` (the run would replace it);
    /// a parent that cannot be written. Leftovers of a killed run into `out` (staging folders,
    /// a previous run moved aside) are removed first; a previous run whose move back did not
    /// happen is restored.
    pub fn prepare(out: &Path, inputs: &[&Path]) -> Result<Staging, FileError> {
        let target = resolve(out)?;
        let (parent, staging_prefix) = hidden(&target, "staging")
            .ok_or_else(|| err(out, "cannot be an output folder (no folder name)"))?;
        let (_, old_prefix) = hidden(&target, "old").expect("the target has a name");
        Self::clean_leftovers(&parent, &target, &staging_prefix, &old_prefix)?;
        if target.is_dir()
            && let Some(why) = foreign_reason(&target)?
        {
            return Err(err(
                out,
                format!("{why}; refusing to replace it: choose a new or empty folder"),
            ));
        }
        if let Some(input) = inputs.iter().find(|i| inside(i, &target)) {
            return Err(err(
                out,
                format!(
                    "holds the input {}; the run replaces the whole folder: choose another \
                     output folder",
                    input.display()
                ),
            ));
        }
        let staging = parent.join(format!("{staging_prefix}{}", std::process::id()));
        if staging.exists() {
            fs::remove_dir_all(&staging)
                .map_err(|e| err(&staging, format!("cannot remove: {e}")))?;
        }
        fs::create_dir(&staging)
            .map_err(|e| err(out, format!("cannot create the output folder: {e}")))?;
        Ok(Staging {
            target,
            staging,
            committed: false,
        })
    }

    /// Removes staging and moved-aside folders of processes that are gone; a moved-aside
    /// previous run whose replacement never arrived goes back into place.
    fn clean_leftovers(
        parent: &Path,
        target: &Path,
        staging_prefix: &str,
        old_prefix: &str,
    ) -> Result<(), FileError> {
        let Ok(entries) = fs::read_dir(parent) else {
            return Ok(());
        };
        for e in entries.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            let (is_old, pid) = if let Some(p) = name.strip_prefix(staging_prefix) {
                (false, p)
            } else if let Some(p) = name.strip_prefix(old_prefix) {
                (true, p)
            } else {
                continue;
            };
            let Ok(pid) = pid.parse::<u32>() else {
                continue;
            };
            if pid == std::process::id() || alive(pid) {
                continue;
            }
            let path = e.path();
            if is_old && fs::symlink_metadata(target).is_err() {
                let _ = fs::rename(&path, target);
                continue;
            }
            fs::remove_dir_all(&path).map_err(|x| err(&path, format!("cannot remove: {x}")))?;
        }
        Ok(())
    }

    /// The folder to write the run's files into.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves the staging folder into place: the previous run (if any) is moved aside, the new
    /// one renamed in, the previous one deleted.
    pub fn commit(mut self) -> Result<(), FileError> {
        let target = self.target.clone();
        if fs::symlink_metadata(&target).is_ok() {
            let (parent, old_prefix) = hidden(&target, "old").expect("the target has a name");
            let old = parent.join(format!("{old_prefix}{}", std::process::id()));
            fs::rename(&target, &old)
                .map_err(|e| err(&target, format!("cannot move the previous run aside: {e}")))?;
            if let Err(e) = fs::rename(&self.staging, &target) {
                let _ = fs::rename(&old, &target);
                return Err(err(&target, format!("cannot move the run into place: {e}")));
            }
            self.committed = true;
            fs::remove_dir_all(&old)
                .map_err(|e| err(&old, format!("cannot remove the previous run: {e}")))?;
        } else {
            fs::rename(&self.staging, &target)
                .map_err(|e| err(&target, format!("cannot move the run into place: {e}")))?;
            self.committed = true;
        }
        Ok(())
    }
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_manifest_is_appended_to_the_summary_text() {
        let dir = tempfile::tempdir().unwrap();
        let summary = "{\n  \"duration_s\": 1.0,\n  \"interrupted\": false\n}";
        fs::write(dir.path().join("summary.json"), summary).unwrap();
        fs::write(dir.path().join("trace.csv"), "t\n").unwrap();
        add_manifest_to_summary(dir.path()).unwrap();
        let text = fs::read_to_string(dir.path().join("summary.json")).unwrap();
        assert!(text.starts_with("{\n  \"duration_s\": 1.0,\n  \"interrupted\": false,\n"));
        let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
        let m = doc["manifest"].as_array().unwrap();
        assert_eq!(m.len(), 1);
        assert_eq!(m[0]["path"], "trace.csv");
        assert_eq!(m[0]["bytes"], 2);
        assert_eq!(
            m[0]["blake3"].as_str().unwrap(),
            blake3::hash(b"t\n").to_hex().as_str()
        );
        assert_eq!(foreign_reason(dir.path()).unwrap(), None);
        // A file the manifest does not list makes the folder foreign; a temporary does not.
        fs::write(dir.path().join(".trace.csv.tmp-7"), "x").unwrap();
        assert_eq!(foreign_reason(dir.path()).unwrap(), None);
        fs::write(dir.path().join("notes.txt"), "x").unwrap();
        assert!(
            foreign_reason(dir.path())
                .unwrap()
                .unwrap()
                .contains("notes.txt")
        );
    }

    proptest::proptest! {
        /// Whatever the summary holds, the manifest is appended without changing a field, and
        /// the text before it is the summary's own, byte for byte.
        #[test]
        fn appending_keeps_every_field(
            fields in proptest::collection::btree_map("[a-z_]{1,12}", -1_000_000i64..1_000_000, 0..8),
            files in proptest::collection::btree_map("[a-z]{1,8}\\.csv", "[ -~]{0,40}", 0..4),
        ) {
            let dir = tempfile::tempdir().unwrap();
            let mut doc = serde_json::Map::new();
            for (k, v) in &fields {
                doc.insert(k.clone(), serde_json::json!(v));
            }
            let summary = serde_json::to_string_pretty(&doc).unwrap();
            fs::write(dir.path().join("summary.json"), &summary).unwrap();
            for (name, text) in &files {
                fs::write(dir.path().join(name), text).unwrap();
            }
            add_manifest_to_summary(dir.path()).unwrap();
            let text = fs::read_to_string(dir.path().join("summary.json")).unwrap();
            let body = summary.trim_end().strip_suffix('}').unwrap().trim_end();
            proptest::prop_assert!(text.starts_with(body));
            let mut back: serde_json::Map<String, serde_json::Value> =
                serde_json::from_str(&text).unwrap();
            let manifest = back.remove("manifest").unwrap();
            proptest::prop_assert_eq!(back, doc);
            let paths: Vec<&str> = manifest
                .as_array()
                .unwrap()
                .iter()
                .map(|e| e["path"].as_str().unwrap())
                .collect();
            let want: Vec<&str> = files.keys().map(String::as_str).collect();
            proptest::prop_assert_eq!(paths, want);
        }
    }

    #[test]
    fn a_failed_run_leaves_the_target_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let staging = Staging::prepare(&out, &[]).unwrap();
        fs::write(staging.path().join("trace.csv"), "half").unwrap();
        drop(staging);
        assert!(!out.exists());
        assert_eq!(
            fs::read_dir(dir.path()).unwrap().count(),
            0,
            "staging removed"
        );
    }
}
