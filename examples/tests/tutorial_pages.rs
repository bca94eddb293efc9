//! A tutorial page shows its example's code, never a copy that could drift:
//! every `rust` and `toml` block of a page is taken word for word from the
//! files of its example (a line `// ...` or `# ...` in a block marks left-out
//! lines: each part between them must be found, in order).

use std::path::Path;

/// Each page and the files of the example it walks through.
const PAGES: &[(&str, &[&str])] = &[
    (
        "docs/tutorials/02-own-robot.md",
        &[
            "examples/own_robot/main.rs",
            "examples/own_robot/arm.rs",
            "examples/own_robot/task.rs",
            "examples/own_robot/three_link_reacher.toml",
        ],
    ),
    (
        "docs/tutorials/03-own-planner-and-router.md",
        &[
            "examples/own_planner_router.rs",
            "examples/own_planner_router.toml",
        ],
    ),
    (
        "docs/tutorials/04-own-agent.md",
        &["examples/own_agent.rs", "examples/own_agent.toml"],
    ),
    (
        "docs/tutorials/05-pusher-4obs.md",
        &["examples/pusher_4obs.rs", "configs/pusher-4obs-mp-sac.toml"],
    ),
    (
        "docs/tutorials/06-timing-and-roadmaps.md",
        &["examples/timing_and_roadmaps.rs"],
    ),
];

fn read(relative: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(relative);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The `rust` and `toml` blocks of a markdown page, with their first line.
fn code_blocks(page: &str) -> Vec<(usize, String)> {
    let mut blocks = Vec::new();
    let mut current: Option<(usize, Vec<&str>)> = None;
    for (n, line) in page.lines().enumerate() {
        match &mut current {
            None if line.starts_with("```rust") || line.starts_with("```toml") => {
                current = Some((n + 2, Vec::new()))
            }
            Some((start, lines)) if line.starts_with("```") => {
                blocks.push((*start, lines.join("\n")));
                current = None;
            }
            Some((_, lines)) => lines.push(line),
            None => {}
        }
    }
    blocks
}

/// The parts of a block between its `// ...` or `# ...` lines.
fn parts(block: &str) -> Vec<String> {
    let mut parts = vec![Vec::new()];
    for line in block.lines() {
        if matches!(line.trim(), "// ..." | "# ...") {
            parts.push(Vec::new());
        } else {
            parts.last_mut().unwrap().push(line);
        }
    }
    parts
        .into_iter()
        .map(|p| p.join("\n"))
        .filter(|p| !p.trim().is_empty())
        .collect()
}

#[test]
fn every_tutorial_page_is_checked() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/tutorials");
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        let page = format!("docs/tutorials/{name}");
        // The quick start has no program behind it: its commands are the
        // CLI's, which cli/tests/docs_commands.rs checks.
        if name.ends_with(".md") && !name.starts_with("01-") {
            assert!(
                PAGES.iter().any(|(p, _)| *p == page),
                "{page} is not in PAGES"
            );
        }
    }
}

#[test]
fn every_code_block_of_a_page_is_taken_from_its_example() {
    for (page, files) in PAGES {
        let text = read(page);
        let sources: Vec<String> = files.iter().map(|f| read(f)).collect();
        let blocks = code_blocks(&text);
        assert!(!blocks.is_empty(), "{page} has no code block");
        for (line, block) in blocks {
            let found = sources.iter().any(|source| {
                let mut from = 0;
                parts(&block)
                    .iter()
                    .all(|part| match source[from..].find(part.as_str()) {
                        Some(at) => {
                            from += at + part.len();
                            true
                        }
                        None => false,
                    })
            });
            assert!(
                found,
                "{page}:{line}: this block is not a word-for-word excerpt of {files:?}:\n{block}"
            );
        }
    }
}

#[test]
fn left_out_lines_and_drift_are_told_apart() {
    let source = "fn a() {\n    one();\n    two();\n    three();\n}\n";
    let block = "fn a() {\n    one();\n    // ...\n    three();\n}";
    let ps = parts(block);
    assert_eq!(ps.len(), 2);
    assert!(ps.iter().all(|p| source.contains(p.as_str())));
    assert!(!source.contains("    one();\n    three();"));
}

#[test]
fn every_example_a_page_runs_exists() {
    let manifest = read("examples/Cargo.toml");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/tutorials");
    let mut pages: Vec<String> = vec!["README.md".into(), "docs/README.md".into()];
    for entry in std::fs::read_dir(&dir).unwrap() {
        let name = entry.unwrap().file_name().into_string().unwrap();
        pages.push(format!("docs/tutorials/{name}"));
    }
    for page in pages {
        let text = read(&page);
        for (at, _) in text.match_indices("--example ") {
            let name: String = text[at + "--example ".len()..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            assert!(
                manifest.contains(&format!("name = \"{name}\"")),
                "{page} runs --example {name}, which examples/Cargo.toml does not have"
            );
        }
    }
}
