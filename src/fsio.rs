//! File input and output at the edge of the tool.
//!
//! Reading gives a clear message naming the file; UTF-8 decoding, with a located diagnostic,
//! is `render::decode_source`. Writing is atomic: data goes to a temporary file in the
//! destination folder, is flushed to disk and renamed over the destination, so a failed run never
//! leaves a half-written output and never replaces a good file with a bad one. Missing parent
//! folders of an output are created first (`snn compile -o build/x/out.rolls` works on a fresh
//! checkout), as `mkdir -p` would.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

/// An I/O failure with the path it happened on, ready to print.
#[derive(Debug)]
pub struct FileError {
    /// The file concerned.
    pub path: PathBuf,
    /// What went wrong, in words.
    pub message: String,
}

impl std::fmt::Display for FileError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for FileError {}

fn err(path: &Path, message: impl Into<String>) -> FileError {
    FileError {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Reads a whole file as bytes.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, FileError> {
    fs::read(path).map_err(|e| err(path, format!("cannot read: {e}")))
}

/// Creates `dir` and its missing parents (nothing to do if it exists).
pub fn create_dir_all(dir: &Path) -> Result<(), FileError> {
    fs::create_dir_all(dir).map_err(|e| err(dir, format!("cannot create folder: {e}")))
}

/// Writes `data` to `path` atomically (temporary file in the same folder, fsync, rename),
/// creating missing parent folders first.
pub fn write_atomic(path: &Path, data: &[u8]) -> Result<(), FileError> {
    write_atomic_with(path, data, None)
}

/// Replaces the existing file `path` with `data` atomically, in place: a symbolic link is
/// followed (the file it points to is replaced, the link stays) and the file keeps its
/// permissions. For rewriting a user's source file (`snn fmt --write`).
pub fn replace_atomic(path: &Path, data: &[u8]) -> Result<(), FileError> {
    let real = fs::canonicalize(path).map_err(|e| err(path, format!("cannot write: {e}")))?;
    let perms = fs::metadata(&real)
        .map_err(|e| err(path, format!("cannot write: {e}")))?
        .permissions();
    write_atomic_with(&real, data, Some(perms)).map_err(|e| err(path, e.message))
}

fn write_atomic_with(
    path: &Path,
    data: &[u8],
    perms: Option<fs::Permissions>,
) -> Result<(), FileError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| err(path, "not a file name"))?
        .to_string_lossy()
        .into_owned();
    // Checked before creating folders: a path without a file name creates nothing.
    create_dir_all(&dir)?;
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(data)?;
        if let Some(p) = perms {
            f.set_permissions(p)?;
        }
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        err(path, format!("cannot write: {e}"))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.bin");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn missing_parent_folders_are_created() {
        let dir = tempfile::tempdir().unwrap();
        let nested = dir.path().join("no/such/dir/out.bin");
        write_atomic(&nested, b"x").unwrap();
        assert_eq!(fs::read(&nested).unwrap(), b"x");
        let names: Vec<_> = fs::read_dir(nested.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["out.bin"], "no temporary left");
    }

    #[test]
    fn a_parent_that_is_a_file_fails_and_keeps_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let blocker = dir.path().join("plain");
        fs::write(&blocker, b"keep").unwrap();
        let e = write_atomic(&blocker.join("out.bin"), b"x").unwrap_err();
        assert!(e.to_string().contains("cannot create folder"), "{e}");
        assert_eq!(fs::read(&blocker).unwrap(), b"keep");
    }

    #[cfg(unix)]
    #[test]
    fn replace_keeps_permissions_and_follows_links() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.snn");
        fs::write(&real, b"old").unwrap();
        fs::set_permissions(&real, fs::Permissions::from_mode(0o640)).unwrap();
        let link = dir.path().join("link.snn");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        replace_atomic(&link, b"new").unwrap();
        assert!(
            fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(fs::read(&real).unwrap(), b"new");
        let mode = fs::metadata(&real).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640);
    }

    #[test]
    fn failed_write_keeps_old_file() {
        let dir = tempfile::tempdir().unwrap();
        // A folder where the file should go: the rename fails, the folder and its content stay.
        let target = dir.path().join("taken");
        fs::create_dir(&target).unwrap();
        fs::write(target.join("inside"), b"old").unwrap();
        let e = write_atomic(&target, b"x").unwrap_err();
        assert!(e.to_string().contains("cannot write"), "{e}");
        assert_eq!(fs::read(target.join("inside")).unwrap(), b"old");
        let names: Vec<_> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["taken"], "no temporary left");
    }
}
