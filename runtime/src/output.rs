//! Every file the runtime writes goes through here; the stages themselves produce bytes
//! (`Trace::trace_csv`, `Summary::to_json`, `LearnedWeights::csv`, ...).
//!
//! Writing is atomic: into a temporary file `.NAME.tmp-PID` beside the target, flushed, synced
//! and renamed over the final name. A run interrupted at any point therefore leaves each output
//! either complete or absent, never truncated; a temporary file left by a killed process is
//! recognisable by its name (the CLI's output folders clean such files up).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary name beside `path` that an atomic write goes through.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// A file written through a buffer into its temporary name; [`AtomicFile::commit`] syncs it
/// and renames it into place, and dropping it uncommitted removes it.
pub(crate) struct AtomicFile {
    file: Option<BufWriter<File>>,
    tmp: PathBuf,
    path: PathBuf,
}

impl AtomicFile {
    /// Starts `path` (its folder must exist).
    pub(crate) fn create(path: PathBuf) -> std::io::Result<AtomicFile> {
        let tmp = temp_path(&path);
        let file = BufWriter::with_capacity(1 << 16, File::create(&tmp)?);
        Ok(AtomicFile {
            file: Some(file),
            tmp,
            path,
        })
    }

    /// Appends `bytes`.
    pub(crate) fn write_all(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        match &mut self.file {
            Some(f) => f.write_all(bytes),
            None => Ok(()),
        }
    }

    /// Discards everything written so far (the file is empty again).
    pub(crate) fn truncate(&mut self) -> std::io::Result<()> {
        use std::io::Seek as _;
        if let Some(f) = &mut self.file {
            f.flush()?;
            let file = f.get_mut();
            file.set_len(0)?;
            file.seek(std::io::SeekFrom::Start(0))?;
        }
        Ok(())
    }

    /// Flushes, syncs and renames the file into place.
    pub(crate) fn commit(mut self) -> std::io::Result<()> {
        let Some(f) = self.file.take() else {
            return Ok(());
        };
        let result = (|| {
            let f = f.into_inner().map_err(|e| e.into_error())?;
            f.sync_all()?;
            std::fs::rename(&self.tmp, &self.path)
        })();
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        result
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes `bytes` to `path` atomically.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut f = AtomicFile::create(path.to_path_buf())?;
    f.write_all(bytes)?;
    f.commit()
}

/// Writes `bytes` as `dir/name` atomically, creating `dir` if missing.
pub(crate) fn write_in(dir: &Path, name: &str, bytes: &[u8]) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    write_atomic(&dir.join(name), bytes)
}

/// Creates `dir` and its missing parents.
pub(crate) fn create_dir(dir: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)
}

/// Runs `write` on a temporary path beside `path`, then renames it over `path` (for writers
/// that need a path of their own, such as the PNG encoder).
pub(crate) fn write_atomic_with<E: From<std::io::Error>>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E> {
    // Keep the extension so that encoders choosing a format by extension still work.
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = temp_path(path).with_extension(format!("part.{ext}"));
    match write(&tmp) {
        Ok(()) => std::fs::rename(&tmp, path).map_err(E::from),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(e)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_dropped_uncommitted_leaves_nothing_and_a_commit_leaves_only_it() {
        let dir = std::env::temp_dir().join(format!("snn-output-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("a.csv");
        let mut f = AtomicFile::create(path.clone()).expect("create");
        f.write_all(b"half").expect("write");
        drop(f);
        assert!(std::fs::read_dir(&dir).expect("list").next().is_none());
        let mut f = AtomicFile::create(path.clone()).expect("create");
        f.write_all(b"old header\n").expect("write");
        f.truncate().expect("truncate");
        f.write_all(b"x,y\n").expect("write");
        f.commit().expect("commit");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .expect("list")
            .map(|e| e.expect("entry").file_name())
            .collect();
        assert_eq!(names, ["a.csv"]);
        assert_eq!(std::fs::read(&path).expect("read"), b"x,y\n");
        std::fs::remove_dir_all(&dir).expect("clean up");
    }
}
