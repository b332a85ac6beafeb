//! The registry of diagnostic codes (`snn_lang::codes`) against the docs: docs/language.md §12
//! lists every registered code with the registry's meaning and nothing else, and no document
//! names a code the registry does not have.

mod common;

use std::collections::BTreeMap;

use snn_lang::codes;

/// `| E0100 | meaning |` or `` | `E1110` | meaning | `` → (code, meaning with `\|` unescaped).
fn table_row(line: &str) -> Option<(String, String)> {
    let rest = line.strip_prefix("| ")?.strip_suffix(" |")?;
    let (code, meaning) = rest.split_once(" | ")?;
    let code = code.trim_matches('`');
    let well_formed = code.len() == 5
        && (code.starts_with('E') || code.starts_with('W'))
        && code[1..].bytes().all(|b| b.is_ascii_digit());
    well_formed.then(|| (code.to_string(), meaning.replace("\\|", "|")))
}

/// The code table rows of docs/language.md's "## 12. Error codes" section.
fn documented() -> BTreeMap<String, String> {
    let doc = common::read("docs/language.md");
    let start = doc
        .find("## 12. Error codes")
        .expect("docs/language.md has §12");
    let section = &doc[start..];
    let end = section[3..].find("\n## ").map_or(section.len(), |i| i + 3);
    let mut out = BTreeMap::new();
    for (code, meaning) in section[..end].lines().filter_map(table_row) {
        assert!(
            out.insert(code.clone(), meaning).is_none(),
            "{code} is listed twice in docs/language.md §12"
        );
    }
    out
}

#[test]
fn every_registered_code_is_documented_with_its_meaning() {
    let docs = documented();
    for c in codes::ALL {
        let Some(meaning) = docs.get(c.id) else {
            panic!("{} is not in docs/language.md §12", c.id);
        };
        assert_eq!(meaning, c.meaning, "{}: docs and registry disagree", c.id);
    }
}

#[test]
fn every_documented_code_is_registered() {
    for code in documented().keys() {
        assert!(
            codes::Code::find(code).is_some(),
            "{code} is documented in docs/language.md §12 but not in snn_lang::codes"
        );
    }
}

#[test]
fn no_document_names_an_unregistered_code() {
    let dir = common::root().join("docs");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("docs/")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    files.sort();
    for path in files {
        let text = std::fs::read_to_string(&path).expect("readable doc");
        let bytes = text.as_bytes();
        for (i, w) in bytes.windows(5).enumerate() {
            let word_start = i == 0 || !bytes[i - 1].is_ascii_alphanumeric();
            let word_end = bytes.get(i + 5).is_none_or(|b| !b.is_ascii_alphanumeric());
            // The end of a range (`E0001`-`E0999`, E1100–E1105) names no code of its own.
            let mut before = &bytes[..i];
            while let Some(rest) = before.strip_suffix(b"`") {
                before = rest;
            }
            let range_end = before.ends_with(b"-") || before.ends_with("–".as_bytes());
            if word_start
                && word_end
                && !range_end
                && (w[0] == b'E' || w[0] == b'W')
                && w[1..].iter().all(u8::is_ascii_digit)
            {
                let code = std::str::from_utf8(w).expect("ascii");
                assert!(
                    codes::Code::find(code).is_some(),
                    "{} names {code}, which snn_lang::codes does not register",
                    path.display()
                );
            }
        }
    }
}

#[test]
fn a_table_row_parses_with_and_without_backticks() {
    assert_eq!(
        table_row("| E0403 | real weight outside 0 < \\|w\\| <= 4 |"),
        Some(("E0403".into(), "real weight outside 0 < |w| <= 4".into()))
    );
    assert_eq!(
        table_row("| `W1040` | warning: silent |"),
        Some(("W1040".into(), "warning: silent".into()))
    );
    assert_eq!(table_row("| code | meaning |"), None);
}
