//! The documentation's links hold: every relative link and image in `README.md` and `docs/*.md`
//! names a file that exists, and every `#anchor` names a heading of the page it points to.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use crate::common;

/// GitHub's heading anchor: lower case, spaces to hyphens, other punctuation dropped.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The lines of a Markdown page outside fenced code blocks.
fn prose(text: &str) -> Vec<&str> {
    let mut fenced = false;
    text.lines()
        .filter(|l| {
            if l.starts_with("```") {
                fenced = !fenced;
                return false;
            }
            !fenced
        })
        .collect()
}

fn anchors(page: &Path) -> HashSet<String> {
    let text = std::fs::read_to_string(page).unwrap_or_default();
    prose(&text)
        .into_iter()
        .filter(|l| l.starts_with('#'))
        .map(|l| slug(l.trim_start_matches('#')))
        .collect()
}

/// `(line number, target)` of every Markdown link and image on a page.
fn links(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let mut rest = line;
        while let Some(p) = rest.find("](") {
            let after = &rest[p + 2..];
            let Some(end) = after.find(')') else { break };
            out.push((i + 1, after[..end].to_string()));
            rest = &after[end..];
        }
    }
    // Links inside code fences are examples, not links.
    let fenced: HashSet<usize> = {
        let mut f = false;
        text.lines()
            .enumerate()
            .filter_map(|(i, l)| {
                if l.starts_with("```") {
                    f = !f;
                    return Some(i + 1);
                }
                f.then_some(i + 1)
            })
            .collect()
    };
    out.retain(|(n, _)| !fenced.contains(n));
    out
}

fn pages() -> Vec<PathBuf> {
    let root = common::repo();
    let mut v = vec![root.join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root.join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.extend(
        std::fs::read_dir(root.join("docs/accuracy"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|e| e == "md")),
    );
    docs.sort();
    v.extend(docs);
    v
}

/// `p` with `.` and `..` resolved by name, without the file system.
fn lexical(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            std::path::Component::ParentDir => {
                out.pop();
            }
            std::path::Component::CurDir => {}
            c => out.push(c),
        }
    }
    out
}

/// Problems with one link from `page`, if any.
fn check(page: &Path, target: &str) -> Option<String> {
    if target.contains("://") || target.starts_with("mailto:") {
        return None;
    }
    let (file, anchor) = target.split_once('#').unwrap_or((target, ""));
    let resolved = if file.is_empty() {
        page.to_path_buf()
    } else {
        page.parent().unwrap().join(file)
    };
    // A clone has nothing beside it: a link out of the repository breaks there, even where it
    // resolves here (as ../shared does on the developers' machines).
    if !lexical(&resolved).starts_with(lexical(&common::repo())) {
        return Some(format!("{target}: points outside the repository"));
    }
    if !resolved.exists() {
        return Some(format!("{target}: no such file ({})", resolved.display()));
    }
    if !anchor.is_empty() && resolved.extension().is_some_and(|e| e == "md") && !anchors(&resolved).contains(anchor) {
        return Some(format!("{target}: {} has no heading #{anchor}", resolved.display()));
    }
    None
}

#[test]
fn every_relative_link_in_the_readme_and_docs_resolves() {
    let mut problems = Vec::new();
    let mut checked = 0;
    for page in pages() {
        let text = std::fs::read_to_string(&page).unwrap();
        for (line, target) in links(&text) {
            checked += 1;
            if let Some(p) = check(&page, &target) {
                problems.push(format!("{}:{line}: {p}", page.display()));
            }
        }
    }
    assert!(checked > 50, "only {checked} links found: is the parser broken?");
    assert!(
        problems.is_empty(),
        "{} broken link(s):\n{}",
        problems.len(),
        problems.join("\n")
    );
}

#[test]
fn the_checker_catches_a_missing_file_and_a_missing_heading() {
    let readme = common::repo().join("README.md");
    assert!(check(&readme, "docs/cli.md").is_none());
    assert!(check(&readme, "docs/no-such-page.md").is_some());
    assert!(check(&readme, "docs/cli.md#no-such-heading").is_some());
    // Out of the repository, though it resolves on a machine with ../shared beside it.
    assert!(check(&readme, "../shared/CONVENTIONS.md").is_some());
    assert!(check(&readme, "docs/../README.md").is_none());
    assert_eq!(
        slug(" Three driver defects, designed around"),
        "three-driver-defects-designed-around"
    );
}

#[test]
fn the_readme_stays_short() {
    let n = std::fs::read_to_string(common::repo().join("README.md"))
        .unwrap()
        .lines()
        .count();
    assert!(n <= 250, "README.md has {n} lines; move detail into docs/");
}
