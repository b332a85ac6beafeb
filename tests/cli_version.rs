//! `snn version` says what this build reads and writes, and says it truthfully: the format
//! versions it prints are the ones in the files it writes. `snn --version` stays one line.

mod common;

use common::{s, snn};

/// The value of the `key: value` line of `snn version`.
fn field<'a>(text: &'a str, key: &str) -> &'a str {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("{key}: ")))
        .unwrap_or_else(|| panic!("no `{key}:` line in\n{text}"))
}

#[test]
fn version_lists_formats_and_target() {
    let (code, out, err) = snn(&["version"]);
    assert_eq!(code, 0, "{err}");
    let version = env!("CARGO_PKG_VERSION");
    assert_eq!(out.lines().next(), Some(format!("snn {version}").as_str()));
    let keys: Vec<&str> = out
        .lines()
        .skip(1)
        .map(|l| l.split(": ").next().expect("a key"))
        .collect();
    assert_eq!(
        keys,
        [
            "image format",
            "profile format",
            "target",
            "language",
            "rust-version"
        ]
    );
    assert_eq!(
        field(&out, "target"),
        "ROLLS (256 neurons, 1 core, 4 excitatory + 4 inhibitory weight levels, plastic array)"
    );
    assert!(field(&out, "rust-version").starts_with("1.95 "), "{out}");

    // The image format printed is the one `snn compile` writes (u16 at byte 8, and the first
    // line of the text form), and the profile format the one `snn profile` writes.
    let image_format: u16 = field(&out, "image format")
        .split(' ')
        .next()
        .and_then(|v| v.parse().ok())
        .expect("a number");
    let dir = tempfile::tempdir().expect("tempdir");
    let image = dir.path().join("reflex.rolls");
    assert_eq!(
        snn(&["compile", "examples/reflex.snn", "-o", s(&image)]).0,
        0
    );
    let bytes = std::fs::read(&image).expect("image");
    assert_eq!(u16::from_le_bytes([bytes[8], bytes[9]]), image_format);
    let (_, text, _) = snn(&["compile", "examples/reflex.snn", "--emit", "text"]);
    assert!(text.starts_with(&format!("rolls-image {image_format}\n")));
    let profile_format = field(&out, "profile format")
        .split(' ')
        .next()
        .expect("a number");
    let profile = dir.path().join("p.toml");
    assert_eq!(snn(&["profile", "--chip", "1", "-o", s(&profile)]).0, 0);
    let written = std::fs::read_to_string(&profile).expect("profile");
    assert!(
        written.contains(&format!("format = {profile_format}\n")),
        "{written}"
    );
}

#[test]
fn dash_dash_version_is_one_line() {
    let (code, out, _) = snn(&["--version"]);
    assert_eq!(code, 0);
    assert_eq!(out, format!("snn {}\n", env!("CARGO_PKG_VERSION")));
}
