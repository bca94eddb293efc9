//! The commands and links of the README and the tutorials exist: every
//! `waymaker …` (or `cargo run --release -- …`) line of their `sh` blocks
//! names a real subcommand, every `--flag` on it is in that subcommand's
//! `--help`, and every relative link points to a file of the repository.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the CLI crate sits in the repository")
        .to_path_buf()
}

/// The README and every page under `docs/tutorials/`.
fn pages() -> Vec<PathBuf> {
    let root = repo();
    let mut pages = vec![root.join("README.md")];
    let mut tutorials: Vec<PathBuf> = std::fs::read_dir(root.join("docs/tutorials"))
        .expect("docs/tutorials exists")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    tutorials.sort();
    assert!(!tutorials.is_empty(), "no tutorial pages");
    pages.extend(tutorials);
    pages
}

/// The command lines of a page's `sh` blocks, continuation lines joined
/// and comments dropped.
fn shell_lines(text: &str) -> Vec<String> {
    let mut lines = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in text.lines() {
        let trimmed = line.trim();
        if let Some(lang) = trimmed.strip_prefix("```") {
            in_sh = !in_sh && matches!(lang, "sh" | "bash" | "console");
            continue;
        }
        if !in_sh {
            continue;
        }
        let code = match trimmed.find(" #") {
            Some(i) => &trimmed[..i],
            None if trimmed.starts_with('#') => "",
            None => trimmed,
        };
        match code.strip_suffix('\\') {
            Some(head) => {
                pending.push_str(head);
                pending.push(' ');
            }
            None => {
                pending.push_str(code);
                if !pending.trim().is_empty() {
                    lines.push(std::mem::take(&mut pending));
                }
                pending.clear();
            }
        }
    }
    lines
}

/// The arguments given to `waymaker` in one command line, per invocation.
fn invocations(line: &str) -> Vec<Vec<String>> {
    line.split(['|', ';'])
        .flat_map(|s| s.split("&&"))
        .filter_map(|segment| {
            let tokens: Vec<&str> = segment.split_whitespace().collect();
            let args = match tokens.as_slice() {
                ["waymaker", rest @ ..] => rest,
                ["cargo", "run", "--release", "--", rest @ ..] => rest,
                ["cargo", "run", "--release", "--bin", "waymaker", "--", rest @ ..] => rest,
                _ => return None,
            };
            let args: Vec<String> = args
                .iter()
                .take_while(|t| !t.starts_with('>'))
                .map(|t| t.to_string())
                .collect();
            Some(args)
        })
        .collect()
}

/// `waymaker SUB --help`, when it succeeds (each asked for once: starting
/// the binary loads libtorch).
fn help(sub: &[String]) -> Option<String> {
    thread_local! {
        static SEEN: RefCell<HashMap<Vec<String>, Option<String>>> = RefCell::new(HashMap::new());
    }
    if let Some(known) = SEEN.with(|s| s.borrow().get(sub).cloned()) {
        return known;
    }
    let out = Command::new(env!("CARGO_BIN_EXE_waymaker"))
        .args(sub)
        .arg("--help")
        .output()
        .expect("running waymaker");
    let text = out
        .status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned());
    SEEN.with(|s| s.borrow_mut().insert(sub.to_vec(), text.clone()));
    text
}

/// The subcommand an invocation names (its first word, or its first two
/// when the first has subcommands of its own) and its help text.
fn subcommand(args: &[String]) -> Option<(Vec<String>, String)> {
    let words: Vec<String> = args
        .iter()
        .take_while(|a| !a.starts_with('-'))
        .take(2)
        .cloned()
        .collect();
    if words.is_empty() {
        return help(&[]).map(|text| (Vec::new(), text));
    }
    let shows =
        |sub: &[String], text: &str| text.contains(&format!("Usage: waymaker {}", sub.join(" ")));
    let first = help(&words[..1]).filter(|text| shows(&words[..1], text))?;
    if words.len() == 2 && first.contains("\nCommands:") {
        let second = help(&words).filter(|text| shows(&words, text))?;
        return Some((words, second));
    }
    Some((words[..1].to_vec(), first))
}

#[test]
fn every_command_in_the_pages_exists_with_its_flags() {
    let mut checked = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).expect("reading a page");
        for line in shell_lines(&text) {
            for args in invocations(&line) {
                let (sub, help) = subcommand(&args).unwrap_or_else(|| {
                    panic!("{}: `{line}`: no such waymaker command", page.display())
                });
                for flag in args.iter().filter(|a| a.starts_with("--")) {
                    let flag = flag.split('=').next().unwrap_or(flag);
                    assert!(
                        help.contains(flag),
                        "{}: `{line}`: `waymaker {}` has no flag {flag}",
                        page.display(),
                        sub.join(" ")
                    );
                }
                checked += 1;
            }
        }
    }
    assert!(checked >= 10, "only {checked} commands found in the pages");
}

#[test]
fn every_relative_link_in_the_pages_exists() {
    for page in pages() {
        let text = std::fs::read_to_string(&page).expect("reading a page");
        let dir = page.parent().expect("a page has a directory");
        for (i, _) in text.match_indices("](") {
            let rest = &text[i + 2..];
            let target = &rest[..rest.find(')').unwrap_or(rest.len())];
            let target = target.split('#').next().unwrap_or(target);
            if target.is_empty() || target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            assert!(
                dir.join(target).exists(),
                "{}: link to {target}, which does not exist",
                page.display()
            );
        }
    }
}

#[test]
fn the_parser_finds_commands_and_flags() {
    let text = "```sh\nwaymaker train x --seed 1 \\\n  --out d  # comment\ncargo run --release -- eval r\n```\n```rust\nwaymaker nope\n```\n";
    let lines = shell_lines(text);
    assert_eq!(lines.len(), 2, "{lines:?}");
    assert_eq!(
        invocations(&lines[0]),
        vec![vec!["train", "x", "--seed", "1", "--out", "d"]]
    );
    assert_eq!(invocations(&lines[1]), vec![vec!["eval", "r"]]);
    assert!(subcommand(&["config".into(), "show".into(), "p".into()])
        .is_some_and(|(s, _)| s == ["config", "show"]));
    assert!(subcommand(&["no-such-command".into()]).is_none());
    assert!(subcommand(&[]).is_some_and(|(s, _)| s.is_empty()));
}
