//! docs/cli.md states facts about the shipped files that the tests can hold it to.

use std::path::Path;

fn read(path: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(path)).expect(path)
}

/// The text of the `## name` section of `doc`.
fn section<'a>(doc: &'a str, name: &str) -> &'a str {
    let start = doc.find(&format!("\n## {name}\n")).expect(name);
    let rest = &doc[start + 1..];
    let end = rest[3..].find("\n## ").map_or(rest.len(), |k| k + 3);
    &rest[..end]
}

#[test]
fn the_demo_section_quotes_the_goal_command_the_shipped_files_use() {
    let controller = read("examples/controller.snn");
    let doc = read("docs/cli.md");
    let demo = section(&doc, "snn demo");
    for exp in ["sweep", "stop_and_go", "learning"] {
        let text = read(&format!("examples/experiments/{exp}.toml"));
        let goal = text
            .lines()
            .find(|l| l.starts_with("goal = "))
            .unwrap_or_else(|| panic!("{exp}.toml sets no goal command"));
        let name = goal.trim_start_matches("goal = ").trim_matches('"');
        assert!(
            controller.contains(&format!("\ncommand {name}[")),
            "{exp}.toml's goal command `{name}` is not a command of the controller"
        );
        assert!(
            demo.contains(&format!("`{goal}`")),
            "docs/cli.md's demo section does not quote `{goal}`"
        );
    }
    // The shipped files match the controller, so the section must not say the demo stops.
    assert!(!demo.contains("instead of running them"), "{demo}");
}
