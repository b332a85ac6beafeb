//! Size limits on the files the tool reads, so that no input can swallow the machine's memory:
//! `snn check /dev/zero`, a FIFO that never ends or a huge sparse file stop with an error at
//! the limit instead. The limits are far above any real input (the largest shipped source is
//! 12 KB, a compiled controller image 136 KB); `docs/cli.md` ("Input limits") documents them.
//!
//! A file's reported size is not trusted (`/dev/zero` and FIFOs report 0): reading stops one
//! byte past the limit, whatever the file claims.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use crate::fsio::FileError;

/// The largest text input read: `.snn` sources, profile and experiment TOML files (16 MiB).
pub const TEXT_LIMIT: u64 = 16 << 20;

/// The largest `.rolls` image read (32 MiB): an image embeds its whole source text, so it may
/// be as large as a source at [`TEXT_LIMIT`] plus its chip state.
pub const IMAGE_LIMIT: u64 = 32 << 20;

/// A limit in words, e.g. "16 MiB".
pub fn describe(limit: u64) -> String {
    format!("{} MiB", limit >> 20)
}

/// The error for a file larger than `limit` bytes of input of kind `what` ("text", "image").
pub fn too_large(path: &Path, limit: u64, what: &str) -> FileError {
    FileError {
        path: path.to_path_buf(),
        message: format!(
            "larger than the {} limit for {what} inputs, not read",
            describe(limit)
        ),
    }
}

/// Reads the whole of file `path`, at most `limit` bytes; a longer file (or stream) is the
/// error [`too_large`], found after reading `limit + 1` bytes. A folder is an error too.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> Result<Vec<u8>, FileError> {
    let bytes = read_up_to(path, limit.saturating_add(1))?;
    if bytes.len() as u64 > limit {
        return Err(too_large(path, limit, what));
    }
    Ok(bytes)
}

/// The first `n` bytes of file `path` (all of it if shorter).
fn read_up_to(path: &Path, n: u64) -> Result<Vec<u8>, FileError> {
    let fail = |message: String| FileError {
        path: path.to_path_buf(),
        message,
    };
    let file = File::open(path).map_err(|e| fail(format!("cannot read: {e}")))?;
    if file.metadata().is_ok_and(|m| m.is_dir()) {
        return Err(fail("cannot read: is a folder, not a file".into()));
    }
    let mut bytes = Vec::new();
    file.take(n)
        .read_to_end(&mut bytes)
        .map_err(|e| fail(format!("cannot read: {e}")))?;
    Ok(bytes)
}

/// Reads a text input (source, profile, experiment) within [`TEXT_LIMIT`].
pub fn read_text(path: &Path) -> Result<Vec<u8>, FileError> {
    read_limited(path, TEXT_LIMIT, "text")
}

/// Reads a `.rolls` image within [`IMAGE_LIMIT`].
pub fn read_image(path: &Path) -> Result<Vec<u8>, FileError> {
    read_limited(path, IMAGE_LIMIT, "image")
}

/// Reads an input that may be an image or a source text, within [`IMAGE_LIMIT`] if
/// `is_image` says its bytes are an image and within [`TEXT_LIMIT`] otherwise.
pub fn read_image_or_text(
    path: &Path,
    is_image: impl Fn(&[u8]) -> bool,
) -> Result<Vec<u8>, FileError> {
    let bytes = read_up_to(path, IMAGE_LIMIT + 1)?;
    let (limit, what) = if is_image(&bytes) {
        (IMAGE_LIMIT, "image")
    } else {
        (TEXT_LIMIT, "text")
    };
    if bytes.len() as u64 > limit {
        return Err(too_large(path, limit, what));
    }
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_at_the_limit_is_read_one_past_it_is_not() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        std::fs::write(&p, b"12345").unwrap();
        assert_eq!(read_limited(&p, 5, "text").unwrap(), b"12345");
        let e = read_limited(&p, 4, "text").unwrap_err();
        assert!(e.to_string().contains("limit for text inputs"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn an_endless_stream_stops_at_the_limit() {
        let e = read_limited(Path::new("/dev/zero"), 1 << 20, "text").unwrap_err();
        assert!(
            e.to_string()
                .starts_with("/dev/zero: larger than the 1 MiB"),
            "{e}"
        );
    }

    #[test]
    fn an_input_of_either_kind_gets_its_kinds_limit() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("f");
        let f = std::fs::File::create(&p).unwrap();
        f.set_len(TEXT_LIMIT + 1).unwrap();
        assert!(read_image_or_text(&p, |_| true).is_ok());
        let e = read_image_or_text(&p, |_| false).unwrap_err();
        assert!(e.to_string().contains("16 MiB limit for text"), "{e}");
        f.set_len(IMAGE_LIMIT + 1).unwrap();
        let e = read_image_or_text(&p, |_| true).unwrap_err();
        assert!(e.to_string().contains("32 MiB limit for image"), "{e}");
    }

    #[test]
    fn a_folder_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_limited(dir.path(), 10, "text").unwrap_err();
        assert!(e.to_string().contains("is a folder"), "{e}");
    }
}
