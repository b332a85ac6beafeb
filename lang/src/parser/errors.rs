//! Syntax errors: a pest failure becomes one [`Diagnostic`] at the furthest position the
//! parser reached (pest's `parse_attempts`, crates.md §1), labelled with what was expected
//! there in words, with character classes and redundant alternatives removed. A reserved word
//! used as a name gets its own message (`E0103`).

use super::Rule;
use crate::codes;
use crate::{Diagnostic, Span};

/// Human words for a rule in "expected ..." messages; `None` hides it.
fn rule_words(r: Rule) -> Option<String> {
    let kw = |s: &str| Some(format!("`{s}`"));
    match r {
        Rule::WHITESPACE | Rule::COMMENT | Rule::EOI | Rule::reserved => None,
        Rule::ident | Rule::name => Some("a name".into()),
        Rule::param_name => Some("a parameter name".into()),
        Rule::int => Some("an integer".into()),
        Rule::number => Some("a number".into()),
        Rule::weight => Some("a weight like `+3`, `-4` or `+0.5`".into()),
        Rule::unit => Some("a unit like `Hz` or `ms`".into()),
        Rule::value => Some("a number with a unit like `800 Hz`".into()),
        Rule::expr | Rule::term | Rule::unary | Rule::range_lo | Rule::range_hi => {
            Some("an expression".into())
        }
        Rule::add_op | Rule::mul_op => Some("an operator".into()),
        Rule::cmp_op => Some("a comparison like `>=`".into()),
        Rule::range_op => Some("`..` or `..=`".into()),
        Rule::pattern => Some("a pattern (`one_to_one`, `all`, `map(...)` or `pairs(...)`)".into()),
        Rule::k_const => kw("const"),
        Rule::k_params => kw("params"),
        Rule::k_pop => kw("pop"),
        Rule::k_relation => kw("relation"),
        Rule::k_wta => kw("wta"),
        Rule::k_connect => kw("connect"),
        Rule::k_plastic => kw("plastic"),
        Rule::k_sensor => kw("sensor"),
        Rule::k_command => kw("command"),
        Rule::k_motor => kw("motor"),
        Rule::k_tonic => kw("tonic"),
        Rule::k_leak => kw("leak"),
        Rule::k_at => kw("at"),
        Rule::k_on => kw("on"),
        Rule::k_rows => kw("rows"),
        Rule::k_cols => kw("cols"),
        Rule::k_release => kw("release"),
        Rule::k_readout => kw("readout"),
        Rule::k_out => kw("out"),
        Rule::k_difference => kw("difference"),
        Rule::k_sum => kw("sum"),
        Rule::k_when => kw("when"),
        Rule::k_and => kw("and"),
        Rule::k_pool => kw("pool"),
        Rule::k_excite => kw("excite"),
        Rule::k_inhibit => kw("inhibit"),
        Rule::k_lateral => kw("lateral"),
        Rule::k_as => kw("as"),
        Rule::k_self => kw("self"),
        Rule::k_from => kw("from"),
        Rule::k_all => kw("all"),
        Rule::k_one_to_one => kw("one_to_one"),
        Rule::k_map => kw("map"),
        Rule::k_pairs => kw("pairs"),
        Rule::k_init => kw("init"),
        Rule::k_low => kw("low"),
        Rule::k_high => kw("high"),
        Rule::k_gate => kw("gate"),
        Rule::k_silent => kw("silent"),
        Rule::k_active => kw("active"),
        Rule::k_always => kw("always"),
        Rule::k_bins => kw("bins"),
        Rule::k_row => kw("row"),
        Rule::k_count => kw("count"),
        Rule::k_clamp => kw("clamp"),
        Rule::k_min => kw("min"),
        Rule::k_max => kw("max"),
        _ => None,
    }
}

/// Converts a pest error into a diagnostic at the furthest failure.
pub(super) fn syntax_error(src: &str, e: pest::error::Error<Rule>) -> Box<Diagnostic> {
    use pest::error::{ErrorVariant, InputLocation};
    let mut pos = match e.location {
        InputLocation::Pos(p) => p,
        InputLocation::Span((s, _)) => s,
    };
    let mut expected: Vec<String> = Vec::new();
    if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
        expected.extend(positives.iter().filter_map(|r| rule_words(*r)));
    }
    if let Some(att) = e.parse_attempts()
        && att.max_position >= pos
    {
        if att.max_position > pos {
            expected.clear();
        }
        pos = att.max_position;
        for cs in att.call_stacks() {
            if let Some(w) = cs.deepest.get_rule().and_then(|r| rule_words(*r)) {
                expected.push(w);
            }
        }
        for t in att.expected_tokens() {
            // Character classes and `_` come from inside names and numbers: noise.
            let t = t.to_string();
            let chars: Vec<char> = t.chars().collect();
            if chars.len() == 4 && chars[1] == '.' && chars[2] == '.' {
                continue;
            }
            let t = t.trim();
            if t.is_empty() || matches!(t, "//" | "/*" | "_") {
                continue;
            }
            expected.push(format!("`{t}`"));
        }
    }
    tidy_expected(src, pos, &mut expected);
    let mut seen = std::collections::BTreeSet::new();
    expected.retain(|x| seen.insert(x.clone()));
    if let Some((start, word)) = keyword_before(src, pos) {
        return Box::new(
            Diagnostic::error(
                codes::E0103,
                format!("`{word}` is a keyword and cannot be a name"),
                Span::new(start, pos),
                "keyword used as a name",
            )
            .with_note("reserved words: const params pop relation wta connect plastic sensor command motor excite inhibit"),
        );
    }
    if let Some(d) =
        unknown_item(src, pos, &expected).or_else(|| non_ascii_name(src, pos, &expected))
    {
        return Box::new(d);
    }
    // At the end of the file, point just after the last token rather than past the text.
    let at_eof = pos >= src.trim_end().len();
    let pos = if at_eof { src.trim_end().len() } else { pos };
    let found = describe_found(src, pos);
    let span = token_span(src, pos);
    let label = if expected.is_empty() {
        format!("unexpected {found}")
    } else {
        format!("expected {}", join_or(&expected))
    };
    let message = if at_eof {
        "unexpected end of file".to_string()
    } else {
        format!("syntax error: unexpected {found}")
    };
    Box::new(Diagnostic::error(codes::E0100, message, span, label))
}

/// Removes redundant alternatives from an "expected" list.
fn tidy_expected(src: &str, pos: usize, expected: &mut Vec<String>) {
    let has = |e: &Vec<String>, w: &str| e.iter().any(|x| x.starts_with(w));
    let words = expected.iter().any(|x| !x.starts_with('`'));
    if words {
        // `+`/`-` start weights and numbers, which are already named.
        expected.retain(|x| x != "`+`" && x != "`-`");
    }
    if has(expected, "a pattern") {
        expected.retain(|x| !matches!(x.as_str(), "`all`" | "`map`" | "`one_to_one`" | "`pairs`"));
    }
    if has(expected, "an expression") {
        expected.retain(|x| {
            !matches!(
                x.as_str(),
                "`min`" | "`max`" | "`(`" | "a name" | "an integer"
            )
        });
    }
    // Right after a name, "a name" only means the name could go on: not useful.
    let after_word = src
        .get(..pos)
        .unwrap_or("")
        .chars()
        .next_back()
        .is_some_and(|c| c.is_alphanumeric() || c == '_');
    if after_word && expected.len() > 1 {
        expected.retain(|x| x != "a name");
    }
}

/// The keyword ending exactly at `pos`, if any (for "keyword used as a name").
fn keyword_before(src: &str, pos: usize) -> Option<(usize, &str)> {
    let head = src.get(..pos)?;
    let start = head
        .char_indices()
        .rev()
        .take_while(|(_, c)| c.is_alphanumeric() || *c == '_')
        .last()
        .map(|(k, _)| k)?;
    let word = &head[start..];
    const RESERVED: &[&str] = &[
        "const", "params", "pop", "relation", "wta", "connect", "plastic", "sensor", "command",
        "motor", "excite", "inhibit",
    ];
    let before = head[..start].trim_end();
    let names_follow = [
        "const", "pop", "relation", "wta", "sensor", "command", "motor",
    ];
    let prev_kw = names_follow.iter().any(|k| before.ends_with(k));
    (RESERVED.contains(&word) && prev_kw).then_some((start, word))
}

fn join_or(items: &[String]) -> String {
    match items {
        [] => String::new(),
        [a] => a.clone(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

/// The span of the token starting at `pos` (at least one byte, at most one word).
fn token_span(src: &str, pos: usize) -> Span {
    let pos = pos.min(src.len());
    let rest = src.get(pos..).unwrap_or("");
    let mut len = 0;
    for (k, c) in rest.char_indices() {
        let word = c.is_alphanumeric() || c == '_';
        if k == 0 {
            len = c.len_utf8();
            if !word {
                break;
            }
        } else if word {
            len = k + c.len_utf8();
        } else {
            break;
        }
    }
    Span::new(pos, pos + len)
}

fn describe_found(src: &str, pos: usize) -> String {
    let s = token_span(src, pos);
    match src.get(s.start as usize..s.end as usize) {
        None | Some("") => "end of file".to_string(),
        Some(t) if t.trim().is_empty() => "whitespace".to_string(),
        Some(t) => format!("`{t}`"),
    }
}

/// The statements a file is made of, in the grammar's order.
const ITEMS: &[&str] = &[
    "const", "params", "pop", "relation", "wta", "connect", "plastic", "sensor", "command", "motor",
];

/// The word (letters of any script, digits, `_`) around `pos`: its start and end.
fn word_at(src: &str, pos: usize) -> Option<(usize, usize)> {
    let is_word = |c: char| c.is_alphanumeric() || c == '_';
    let head = src.get(..pos)?;
    let start = head
        .char_indices()
        .rev()
        .take_while(|(_, c)| is_word(*c))
        .last()
        .map_or(pos, |(k, _)| k);
    let rest = src.get(pos..)?;
    let end = pos
        + rest
            .char_indices()
            .find(|(_, c)| !is_word(*c))
            .map_or(rest.len(), |(k, _)| k);
    (end > start).then_some((start, end))
}

/// True if `start` is where a statement may begin: outside every `{}` block, after the file's
/// start, a `;` or a `}` (comments skipped).
fn at_item_start(src: &str, start: usize) -> bool {
    let mut head = src.get(..start).unwrap_or("");
    loop {
        let t = head.trim_end();
        if let Some(open) = t.strip_suffix("*/").and_then(|t| t.rfind("/*")) {
            head = &t[..open];
        } else if let Some(line_start) = t.rfind('\n').map_or(Some(0), |k| Some(k + 1))
            && let Some(c) = t[line_start..].find("//")
        {
            head = &t[..line_start + c];
        } else {
            head = t;
            break;
        }
    }
    let depth = head.matches('{').count() as i64 - head.matches('}').count() as i64;
    depth == 0 && (head.is_empty() || head.ends_with(';') || head.ends_with('}'))
}

/// `popp b[N];`: a word where a statement begins that is none of the statement keywords. The
/// parser stops inside it (`pop` matched, then a name character), which alone reads as
/// "unexpected `p`".
fn unknown_item(src: &str, pos: usize, expected: &[String]) -> Option<Diagnostic> {
    let (start, end) = word_at(src, pos)?;
    let word = &src[start..end];
    if ITEMS.contains(&word) || !at_item_start(src, start) {
        return None;
    }
    // At a statement's start the parser either expected the statement keywords or stopped
    // inside the word after one of them.
    let keyword_expected = expected.iter().any(|e| e == "`pop`");
    if !keyword_expected && pos == start {
        return None;
    }
    let limit = word.chars().count().div_ceil(3).max(1);
    let closest = ITEMS
        .iter()
        .map(|k| (crate::check::distance(word, k), *k))
        .filter(|(d, k)| *d <= limit || word.starts_with(k))
        .min();
    let message = match closest {
        Some((_, k)) => format!("unknown item `{word}`, did you mean `{k}`?"),
        None => format!("unknown item `{word}`"),
    };
    Some(
        Diagnostic::error(
            codes::E0100,
            message,
            Span::new(start, end),
            "not a statement keyword",
        )
        .with_note(format!(
            "a statement starts with {}",
            join_or(&quoted(ITEMS))
        )),
    )
}

/// `pop ône[3];`: a name with a non-ASCII letter, where the parser expected a name (or
/// stopped inside one, after its ASCII prefix).
fn non_ascii_name(src: &str, pos: usize, expected: &[String]) -> Option<Diagnostic> {
    let (start, end) = word_at(src, pos)?;
    let word = &src[start..end];
    let bad = word.chars().find(|c| !c.is_ascii())?;
    let name_expected = expected.iter().any(|e| e == "a name");
    if !name_expected && pos == start {
        return None;
    }
    Some(
        Diagnostic::error(
            codes::E0100,
            format!("`{word}` is not a valid name: names are ASCII (letters, digits, `_`)"),
            Span::new(start, end),
            format!("`{bad}` is not ASCII"),
        )
        .with_note("a name starts with a letter or `_`, then letters, digits or `_`, all ASCII"),
    )
}

fn quoted(words: &[&str]) -> Vec<String> {
    words.iter().map(|w| format!("`{w}`")).collect()
}
