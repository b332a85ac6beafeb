//! Syntax errors that name the mistake rather than the character the parser stopped at.

fn error(src: &str) -> snn_lang::Diagnostic {
    let mut diags = snn_lang::parse(src).expect_err("a syntax error");
    assert_eq!(diags.len(), 1, "{src}");
    diags.remove(0)
}

fn spanned<'a>(src: &'a str, d: &snn_lang::Diagnostic) -> &'a str {
    &src[d.primary.span.start as usize..d.primary.span.end as usize]
}

#[test]
fn a_word_that_starts_like_a_keyword_is_an_unknown_item() {
    for (src, word, want) in [
        (
            "const N = 2;\npopp b[N];\n",
            "popp",
            "unknown item `popp`, did you mean `pop`?",
        ),
        (
            "pop a[2];\nconects a -> a all +1;\n",
            "conects",
            "did you mean `connect`?",
        ),
        (
            "pop a[2] { leak tau1; }\nwta_x w[3];\n",
            "wta_x",
            "did you mean `wta`?",
        ),
        ("// c\nneuron a[3];\n", "neuron", "unknown item `neuron`"),
    ] {
        let d = error(src);
        assert_eq!(d.code, "E0100");
        assert!(d.message.contains(want), "{src}: {}", d.message);
        assert_eq!(spanned(src, &d), word, "{src}");
    }
    // Inside a block a word is a setting, not an item.
    let src = "pop a[2] {\n    leek tau1;\n}\n";
    assert!(!error(src).message.contains("unknown item"), "{src}");
}

#[test]
fn a_non_ascii_name_says_names_are_ascii() {
    for (src, word) in [
        ("pop ône[3];\n", "ône"),
        ("pop a[3];\npop oñe[3];\n", "oñe"),
        ("pop a[3];\nconnect a -> ône all +1;\n", "ône"),
    ] {
        let d = error(src);
        assert_eq!(d.code, "E0100");
        assert!(
            d.message.contains("names are ASCII (letters, digits, `_`)"),
            "{src}: {}",
            d.message
        );
        assert_eq!(spanned(src, &d), word, "{src}");
    }
    // `µs` is a unit, not a name.
    assert!(snn_lang::parse("params {\n    pulse = 10 µs;\n}\n").is_ok());
}
