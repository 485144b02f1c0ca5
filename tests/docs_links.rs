#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
//! Every relative link and picture of `README.md` and `docs/*.md` resolves: the file
//! exists, and an `#anchor` names a heading of the target page (GitHub's slugs). Web
//! links are not fetched (no network here); their form is checked.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// The markdown pages of the repository.
fn pages(root: &Path) -> Vec<PathBuf> {
    let mut pages = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

/// The page's lines outside fenced code blocks, with their numbers, inline code removed.
fn prose_lines(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced {
            continue;
        }
        // Drop `inline code` spans.
        let mut kept = String::new();
        let mut in_code = false;
        for c in line.chars() {
            if c == '`' {
                in_code = !in_code;
            } else if !in_code {
                kept.push(c);
            }
        }
        out.push((i + 1, kept));
    }
    out
}

/// GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens.
fn slug(heading: &str) -> String {
    // A link inside a heading counts by its text.
    let mut text = String::new();
    let mut rest = heading;
    while let Some(open) = rest.find('[') {
        text.push_str(&rest[..open]);
        match rest[open..].find("](") {
            Some(close) => {
                text.push_str(&rest[open + 1..open + close]);
                let after = &rest[open + close + 2..];
                rest = after.find(')').map_or("", |e| &after[e + 1..]);
            }
            None => {
                rest = &rest[open + 1..];
            }
        }
    }
    text.push_str(rest);
    text.to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

/// The anchors of a page's headings (repeated headings get `-1`, `-2`, … as on GitHub).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            continue;
        }
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if fenced || hashes == 0 || hashes > 6 || !line[hashes..].starts_with(' ') {
            continue;
        }
        let base = slug(line[hashes..].trim());
        let mut anchor = base.clone();
        let mut n = 0;
        while seen.contains(&anchor) {
            n += 1;
            anchor = format!("{base}-{n}");
        }
        seen.insert(anchor);
    }
    seen
}

/// `(line, target)` of every `[text](target)` and `![alt](target)` of a page.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (number, line) in prose_lines(text) {
        let mut rest = line.as_str();
        while let Some(at) = rest.find("](") {
            let after = &rest[at + 2..];
            let Some(end) = after.find(')') else { break };
            out.push((number, after[..end].trim().to_string()));
            rest = &after[end + 1..];
        }
    }
    out
}

/// Every broken link of the pages under `root`, as `file:line: target: why`.
fn broken_links(root: &Path) -> Vec<String> {
    let mut problems = Vec::new();
    for page in pages(root) {
        let text = std::fs::read_to_string(&page).unwrap();
        let shown = page
            .strip_prefix(root)
            .unwrap_or(&page)
            .display()
            .to_string();
        for (line, target) in links(&text) {
            let problem = |why: &str| format!("{shown}:{line}: ({target}): {why}");
            if target.starts_with("http://") || target.starts_with("https://") {
                if target.contains(' ') {
                    problems.push(problem("a web address with a space"));
                }
                continue;
            }
            if target.is_empty() || target.starts_with("mailto:") {
                continue;
            }
            let (path, anchor) = match target.split_once('#') {
                Some((p, a)) => (p, Some(a)),
                None => (target.as_str(), None),
            };
            let file = if path.is_empty() {
                page.clone()
            } else {
                page.parent().unwrap().join(path)
            };
            if !file.exists() {
                problems.push(problem("no such file"));
                continue;
            }
            if let Some(anchor) = anchor {
                if file.extension().is_none_or(|e| e != "md") {
                    problems.push(problem("an anchor into a page that is not markdown"));
                    continue;
                }
                let target_text = std::fs::read_to_string(&file).unwrap();
                if !anchors(&target_text).contains(anchor) {
                    problems.push(problem("no heading has this anchor"));
                }
            }
        }
    }
    problems
}

#[test]
fn every_link_of_the_readme_and_the_docs_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let problems = broken_links(root);
    assert!(
        problems.is_empty(),
        "{} broken link(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_checker_finds_missing_files_and_anchors() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("docs")).unwrap();
    std::fs::write(
        dir.path().join("README.md"),
        "# Top\n\nSee [usage](docs/usage.md#the-run-command--one-room), \
         [gone](docs/gone.md), [bad anchor](docs/usage.md#nowhere), \
         [here](#top) and `[code](not/checked.md)`.\n\n```\n[fenced](nope.md)\n```\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("docs/usage.md"),
        "# Usage\n\n## The `run` command — one room\n\n![pic](../README.md)\n",
    )
    .unwrap();
    let problems = broken_links(dir.path());
    assert_eq!(problems.len(), 2, "{problems:#?}");
    assert!(problems[0].starts_with("README.md:3: (docs/gone.md): no such file"));
    assert!(problems[1].starts_with("README.md:3: (docs/usage.md#nowhere): no heading"));
}

/// Every `.rs` file under `dir`, sorted.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// What the code's comments and texts (the `--help` texts among them: clap takes them
/// from the doc comments) refer to that is not there, as `file:line: reference: why`: a
/// repository path under `docs/`, `tools/`, `tests/` or `fuzz/` that does not exist, an
/// anchor of a docs page that no heading has, and the map or the README named for text
/// that lives in `docs/` (`DESIGN.md`, outside the repository; `the README`, a front page).
fn broken_source_references(root: &Path) -> Vec<String> {
    const PREFIXES: [&str; 4] = ["docs/", "tools/", "tests/", "fuzz/"];
    let path_char = |c: char| c.is_ascii_alphanumeric() || "_-./#".contains(c);
    let mut problems = Vec::new();
    for file in rust_files(&root.join("src")) {
        let text = std::fs::read_to_string(&file).unwrap();
        let shown = file
            .strip_prefix(root)
            .unwrap_or(&file)
            .display()
            .to_string();
        for (number, line) in text.lines().enumerate() {
            let problem =
                |reference: &str, why: &str| format!("{shown}:{}: {reference}: {why}", number + 1);
            if line.contains("DESIGN.md") {
                problems.push(problem(
                    "DESIGN.md",
                    "outside the repository: docs/architecture.md is the map",
                ));
            }
            for said in ["the README", "README's", "README,"] {
                if line.contains(said) {
                    problems.push(problem(
                        said,
                        "the README is a front page: name the docs/ page",
                    ));
                }
            }
            let mut starts: Vec<usize> = PREFIXES
                .iter()
                .flat_map(|prefix| line.match_indices(prefix).map(|(at, _)| at))
                .collect();
            starts.sort_unstable();
            for at in starts {
                // Only a whole path: not the tail of another word (`src/docs/…`).
                if line[..at].chars().next_back().is_some_and(path_char) {
                    continue;
                }
                let reference: String = line[at..].chars().take_while(|&c| path_char(c)).collect();
                let reference = reference.trim_end_matches(['.', ',']);
                let (path, anchor) = match reference.split_once('#') {
                    Some((p, a)) => (p, Some(a)),
                    None => (reference, None),
                };
                // A folder (`docs/`) and a pattern (`tests/snapshots/*.png`) are not checked.
                if path.ends_with('/') || path.contains('*') {
                    continue;
                }
                let target = root.join(path);
                if !target.exists() {
                    problems.push(problem(reference, "no such file"));
                } else if let Some(anchor) = anchor
                    && target.extension().is_some_and(|e| e == "md")
                    && !anchors(&std::fs::read_to_string(&target).unwrap()).contains(anchor)
                {
                    problems.push(problem(reference, "no heading has this anchor"));
                }
            }
        }
    }
    problems
}

#[test]
fn every_reference_of_the_code_and_its_help_texts_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let problems = broken_source_references(root);
    assert!(
        problems.is_empty(),
        "{} broken reference(s) in src/:\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_source_checker_finds_missing_paths_anchors_and_stale_names() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("src")).unwrap();
    std::fs::create_dir_all(dir.path().join("docs")).unwrap();
    std::fs::create_dir_all(dir.path().join("tools")).unwrap();
    std::fs::write(dir.path().join("docs/usage.md"), "# Usage\n\n## The run\n").unwrap();
    std::fs::write(dir.path().join("tools/make.py"), "").unwrap();
    std::fs::write(
        dir.path().join("src/lib.rs"),
        "//! See docs/usage.md#the-run, tools/make.py and tests/snapshots/*.png.\n\
         //! Gone: docs/gone.md, tools/old.py; docs/usage.md#nowhere.\n\
         /// As the README says; the layers (DESIGN.md).\n",
    )
    .unwrap();
    let problems = broken_source_references(dir.path());
    assert_eq!(problems.len(), 5, "{problems:#?}");
    assert!(problems[0].contains("src/lib.rs:2: docs/gone.md: no such file"));
    assert!(problems[1].contains("tools/old.py: no such file"));
    assert!(problems[2].contains("docs/usage.md#nowhere: no heading"));
    assert!(problems[3].contains(":3: DESIGN.md"));
    assert!(problems[4].contains(":3: the README"));
}
