//! File input and output at the edge of the tool.
//!
//! Reading gives a clear message naming the file; UTF-8 decoding, with a located diagnostic,
//! is `render::decode_source`. Writing a regular file is atomic: data goes to a temporary file in
//! the destination folder, is flushed to disk and renamed over the destination, so a failed run
//! never leaves a half-written output and never replaces a good file with a bad one. A device
//! or FIFO is written through, never replaced; an output that is the command's input is
//! refused. Missing parent folders of an output are created first (`snn compile -o
//! build/x/out.rolls` works on a fresh checkout), as `mkdir -p` would.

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

/// Reads a whole file as bytes, within the larger input limit ([`crate::limits::IMAGE_LIMIT`]):
/// no input is read without a limit.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, FileError> {
    crate::limits::read_limited(path, crate::limits::IMAGE_LIMIT, "image")
}

/// Creates `dir` and its missing parents (nothing to do if it exists).
pub fn create_dir_all(dir: &Path) -> Result<(), FileError> {
    fs::create_dir_all(dir).map_err(|e| err(dir, format!("cannot create folder: {e}")))
}

/// Writes `data` to `path`, creating missing parent folders first.
///
/// A regular file (or a new name) is replaced atomically (temporary file in the same folder,
/// fsync, rename). A character device or FIFO (`-o /dev/null`, `-o /dev/stdout`, a named pipe)
/// is opened and written through: renaming over it would replace the node itself. A symbolic
/// link is followed, as `snn fmt --write` does: the file it points to is written, the link
/// stays. Anything else (a folder, a block device, a socket, a dangling link) is refused.
pub fn write_atomic(path: &Path, data: &[u8]) -> Result<(), FileError> {
    match destination(path)? {
        Destination::New => write_atomic_with(path, data, None),
        Destination::Regular(real) => write_atomic_with(&real, data, None),
        Destination::Stream => write_through(path, data),
    }
}

/// Replaces the existing file `path` with `data` atomically, in place: a symbolic link is
/// followed (the file it points to is replaced, the link stays) and the file keeps its
/// permissions. For rewriting a user's source file (`snn fmt --write`).
pub fn replace_atomic(path: &Path, data: &[u8]) -> Result<(), FileError> {
    match destination(path)? {
        Destination::Stream => write_through(path, data),
        Destination::New | Destination::Regular(_) => {
            let real =
                fs::canonicalize(path).map_err(|e| err(path, format!("cannot write: {e}")))?;
            let perms = fs::metadata(&real)
                .map_err(|e| err(path, format!("cannot write: {e}")))?
                .permissions();
            write_atomic_with(&real, data, Some(perms)).map_err(|e| err(path, e.message))
        }
    }
}

/// What an output path names, as far as writing it goes.
enum Destination {
    /// Nothing yet: create it.
    New,
    /// A regular file, at this path (a symbolic link resolved to its target).
    Regular(PathBuf),
    /// A character device or FIFO: written through, never replaced.
    Stream,
}

fn destination(path: &Path) -> Result<Destination, FileError> {
    let link = match fs::symlink_metadata(path) {
        Ok(m) => m,
        // A missing name, or a parent that is a file (reported when creating the folders).
        Err(e)
            if matches!(
                e.kind(),
                std::io::ErrorKind::NotFound | std::io::ErrorKind::NotADirectory
            ) =>
        {
            return Ok(Destination::New);
        }
        Err(e) => return Err(err(path, format!("cannot write: {e}"))),
    };
    // Follows a link (several, and /proc's magic links such as /dev/stdout's target).
    let meta = fs::metadata(path).map_err(|e| {
        if link.file_type().is_symlink() {
            err(path, format!("is a symbolic link to a missing file: {e}"))
        } else {
            err(path, format!("cannot write: {e}"))
        }
    })?;
    let ft = meta.file_type();
    if ft.is_file() {
        return if link.file_type().is_symlink() {
            fs::canonicalize(path)
                .map(Destination::Regular)
                .map_err(|e| err(path, format!("cannot write: {e}")))
        } else {
            Ok(Destination::Regular(path.to_path_buf()))
        };
    }
    if ft.is_dir() {
        return Err(err(path, "cannot write: it is a folder"));
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if ft.is_char_device() || ft.is_fifo() {
            return Ok(Destination::Stream);
        }
    }
    Err(err(
        path,
        "is not a regular file, a character device or a FIFO; refusing to write it",
    ))
}

/// Writes into an existing character device or FIFO as it is (no temporary, no rename).
fn write_through(path: &Path, data: &[u8]) -> Result<(), FileError> {
    let mut f = fs::OpenOptions::new()
        .write(true)
        .open(path)
        .map_err(|e| err(path, format!("cannot write: {e}")))?;
    f.write_all(data)
        .and_then(|()| f.flush())
        .map_err(|e| err(path, format!("cannot write: {e}")))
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

/// Whether `a` and `b` name the same existing file: the same device and inode (so `./x` and
/// `x`, a symbolic link and its target, and two hard links match), or on other systems the
/// same canonical path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (fs::metadata(a), fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (fs::canonicalize(a), fs::canonicalize(b)) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// Refuses an output `out` that is one of the command's `inputs` (by file identity), so
/// `snn compile s.snn -o ./s.snn` cannot replace the source with the image. A device or FIFO
/// read and written (`/dev/null`) is left alone: writing it replaces nothing.
pub fn refuse_input_as_output(out: &Path, inputs: &[&Path]) -> Result<(), FileError> {
    if !fs::metadata(out).is_ok_and(|m| m.is_file()) {
        return Ok(());
    }
    match inputs.iter().find(|i| same_file(out, i)) {
        Some(input) => Err(err(
            out,
            format!(
                "is the input {}; refusing to overwrite it (choose another output)",
                input.display()
            ),
        )),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names of the entries of `dir`.
    fn names_in(dir: &Path) -> Vec<std::ffi::OsString> {
        fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect()
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.bin");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        let names = names_in(dir.path());
        assert_eq!(names.len(), 1, "{names:?}");
    }

    #[test]
    fn missing_parent_folders_are_created() {
        let dir = tempfile::tempdir().unwrap();
        let nested = dir.path().join("no/such/dir/out.bin");
        write_atomic(&nested, b"x").unwrap();
        assert_eq!(fs::read(&nested).unwrap(), b"x");
        assert_eq!(
            names_in(nested.parent().unwrap()),
            ["out.bin"],
            "no temporary left"
        );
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

    #[cfg(unix)]
    #[test]
    fn a_link_is_written_through_and_the_input_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let real = dir.path().join("real.rolls");
        fs::write(&real, b"old").unwrap();
        let link = dir.path().join("link.rolls");
        std::os::unix::fs::symlink(&real, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(fs::symlink_metadata(&link).unwrap().is_symlink());
        assert_eq!(fs::read(&real).unwrap(), b"new");
        // By identity: the link, a hard link and another spelling all name the input.
        let hard = dir.path().join("hard.rolls");
        fs::hard_link(&real, &hard).unwrap();
        let dotted = dir.path().join(".").join("real.rolls");
        for out in [&link, &hard, &dotted] {
            let e = refuse_input_as_output(out, &[&real]).unwrap_err();
            assert!(e.to_string().contains("refusing to overwrite"), "{e}");
        }
        let other = dir.path().join("other.rolls");
        fs::write(&other, b"x").unwrap();
        refuse_input_as_output(&other, &[&real]).unwrap();
        refuse_input_as_output(&dir.path().join("new.rolls"), &[&real]).unwrap();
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
        assert_eq!(names_in(dir.path()), ["taken"], "no temporary left");
    }
}
