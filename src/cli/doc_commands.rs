//! Every `traco-sumo` command shown in README.md and docs/*.md parses with this CLI, and
//! every subcommand it names answers `--help`: a renamed flag or subcommand fails here
//! until the docs say the new name.
//!
//! Commands are taken from code blocks (fenced, or indented by four spaces) and from inline
//! code spans that start with `traco-sumo `; `cargo run --release -- ARGS` (not `--example`) counts as
//! `traco-sumo ARGS`. A `# comment`, a pipe and a redirection end a command. A command with
//! `...` in it is elided, and a bare subcommand in prose only names it: for both only the
//! subcommand's `--help` is checked.

use std::path::{Path, PathBuf};

use clap::error::ErrorKind;
use clap::{CommandFactory, Parser};

use super::Cli;

/// One command shown in a document.
#[derive(Debug)]
struct Shown {
    place: String,
    args: Vec<String>,
}

fn documents() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .expect("docs/ exists")
        .map(|e| e.expect("readable docs/").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    files.extend(docs);
    files
}

/// The arguments after `traco-sumo` (or after `cargo run ... --`) in one shell line.
fn commands_in_line(line: &str) -> Vec<Vec<String>> {
    let line = match line.find(" #") {
        Some(i) => &line[..i],
        None if line.trim_start().starts_with('#') => "",
        None => line,
    };
    let tokens: Vec<&str> = line.split_whitespace().collect();
    let mut found = Vec::new();
    for segment in tokens.split(|t| matches!(*t, "|" | "&&" | ";")) {
        let end = segment
            .iter()
            .position(|t| t.starts_with('>') || t.starts_with("2>") || *t == "<")
            .unwrap_or(segment.len());
        let segment = &segment[..end];
        let start = if let Some(i) = segment
            .iter()
            .position(|t| *t == "traco-sumo" || t.ends_with("/traco-sumo"))
        {
            Some(i + 1)
        } else if segment.starts_with(&["cargo", "run"]) && !segment.contains(&"--example") {
            // `cargo run --example NAME -- ARGS` runs a diagnostic program, not this CLI.
            segment.iter().position(|t| *t == "--").map(|i| i + 1)
        } else {
            None
        };
        if let Some(start) = start {
            let args: Vec<String> = segment[start..].iter().map(|t| t.to_string()).collect();
            if args.first().is_some_and(|a| a != "...") {
                found.push(args);
            }
        }
    }
    found
}

/// Every command shown in `text` (a markdown file called `name`).
fn shown_commands(name: &str, text: &str) -> Vec<Shown> {
    let mut out = Vec::new();
    let mut fenced = false;
    let mut pending: Option<(usize, String)> = None;
    for (k, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        let code = fenced || line.starts_with("    ");
        if code {
            let (start, mut joined) = pending.take().unwrap_or((k + 1, String::new()));
            joined.push_str(line.trim_end().trim_end_matches('\\'));
            joined.push(' ');
            if line.trim_end().ends_with('\\') {
                pending = Some((start, joined));
                continue;
            }
            for args in commands_in_line(&joined) {
                out.push(Shown {
                    place: format!("{name}:{start}"),
                    args,
                });
            }
            continue;
        }
        pending = None;
        for (i, span) in line.split('`').enumerate() {
            if i % 2 == 1 && span.starts_with("traco-sumo ") {
                for args in commands_in_line(span) {
                    out.push(Shown {
                        place: format!("{name}:{}", k + 1),
                        args,
                    });
                }
            }
        }
    }
    out
}

fn all_shown() -> Vec<Shown> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    documents()
        .iter()
        .flat_map(|path| {
            let text = std::fs::read_to_string(path).expect("readable document");
            let name = path
                .strip_prefix(root)
                .unwrap_or(path)
                .display()
                .to_string();
            shown_commands(&name, &text)
        })
        .collect()
}

/// The subcommand path at the start of `args` (`["bench", "train"]` of `bench train ...`).
fn subcommand_path(args: &[String]) -> Vec<String> {
    let mut command = Cli::command();
    let mut path = Vec::new();
    for arg in args {
        let Some(sub) = command.find_subcommand(arg).cloned() else {
            break;
        };
        path.push(arg.clone());
        command = sub;
    }
    path
}

fn parse(args: &[String]) -> Result<Cli, clap::Error> {
    Cli::try_parse_from(std::iter::once("traco-sumo".to_string()).chain(args.iter().cloned()))
}

#[test]
fn every_command_in_the_readme_and_docs_parses() {
    let shown = all_shown();
    let mut failures = Vec::new();
    for s in &shown {
        if s.args.iter().any(|a| a.starts_with('[')) {
            failures.push(format!(
                "{}: `{}`: write a command that runs, not [optional] syntax",
                s.place,
                s.args.join(" ")
            ));
            continue;
        }
        // `...` elides arguments; a bare subcommand (`traco-sumo fcd-summary` in prose)
        // names it: both are checked by their `--help` only.
        if s.args.iter().any(|a| a.contains("...")) || subcommand_path(&s.args) == s.args {
            continue;
        }
        if let Err(e) = parse(&s.args) {
            if !matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                failures.push(format!("{}: `{}`:\n{e}", s.place, s.args.join(" ")));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The extraction itself works: the docs show many commands, the tour's among them.
    assert!(shown.len() >= 40, "only {} commands found", shown.len());
    assert!(shown
        .iter()
        .any(|s| s.place.starts_with("README.md") && s.args[0] == "fcd-summary"));
}

#[test]
fn every_subcommand_the_docs_name_answers_help_and_every_subcommand_is_shown() {
    let mut paths: Vec<Vec<String>> = all_shown()
        .iter()
        .map(|s| subcommand_path(&s.args))
        .collect();
    paths.sort();
    paths.dedup();
    let mut failures = Vec::new();
    for path in &paths {
        if path.is_empty() {
            continue;
        }
        let mut args = path.clone();
        args.push("--help".into());
        match parse(&args) {
            Err(e) if e.kind() == ErrorKind::DisplayHelp => {}
            other => failures.push(format!("{}: {other:?}", args.join(" "))),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // Every subcommand of the CLI appears in the docs at least once.
    let cli = Cli::command();
    for top in cli.get_subcommands() {
        let name = top.get_name().to_string();
        let subs: Vec<String> = top
            .get_subcommands()
            .map(|s| s.get_name().to_string())
            .collect();
        let wanted: Vec<Vec<String>> = if subs.is_empty() {
            vec![vec![name.clone()]]
        } else {
            subs.iter().map(|s| vec![name.clone(), s.clone()]).collect()
        };
        for w in wanted {
            assert!(
                paths.contains(&w),
                "`traco-sumo {}` is not shown in README.md or docs/",
                w.join(" ")
            );
        }
    }
}

#[test]
fn the_extraction_follows_the_rules() {
    let text = "\
```sh
traco-sumo train --net tollgate   # comment --bogus
xvfb-run -a traco-sumo replay --run r --record f
```

    cargo run --release -- bench traci --repeats 5
    cargo run --release --example junction_manager -- 10 60 10
    zcat a.gz | ./target/release/traco-sumo fcd-summary - --out b > c.csv
    traco-sumo train --net x \\
        --steps 5

Inline `traco-sumo nets list` and `traco-sumo ...` and `cargo build`.
";
    let shown = shown_commands("t.md", text);
    let got: Vec<String> = shown
        .iter()
        .map(|s| format!("{} {}", s.place, s.args.join(" ")))
        .collect();
    assert_eq!(
        got,
        [
            "t.md:2 train --net tollgate",
            "t.md:3 replay --run r --record f",
            "t.md:6 bench traci --repeats 5",
            "t.md:8 fcd-summary - --out b",
            "t.md:9 train --net x --steps 5",
            "t.md:12 nets list",
        ]
    );
    assert_eq!(
        subcommand_path(&shown[2].args),
        ["bench".to_string(), "traci".to_string()]
    );
    // A flag that does not exist is caught.
    let bad = commands_in_line("traco-sumo train --nett tollgate").remove(0);
    assert!(parse(&bad).is_err());
}
