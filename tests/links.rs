//! Nothing in the repository points outside it: a fresh clone has no
//! folder beside it, so no file may name the `shared` folder beside the
//! repository (which held the external model spec the project was written
//! from; the model is `docs/model.md`), and every relative link of a
//! Markdown file must name a file of the repository that exists. `.ci/` may
//! use tools from outside.

use std::path::{Component, Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Folders never walked: build outputs, virtual environments, git, and
/// `.ci/` (CI's optional tools may live outside the repository).
const SKIP: [&str; 7] = [
    "target",
    ".git",
    ".ci",
    ".venv",
    "venv",
    "node_modules",
    "__pycache__",
];

/// Every text file of the repository, relative to its root, sorted.
fn text_files() -> Vec<(PathBuf, String)> {
    let root = Path::new(ROOT);
    let mut out = Vec::new();
    let mut todo = vec![root.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                if !SKIP.contains(&name.as_str()) {
                    todo.push(p);
                }
            } else if let Ok(text) = std::fs::read_to_string(&p) {
                out.push((p.strip_prefix(root).unwrap().to_path_buf(), text));
            }
        }
    }
    out.sort();
    out
}

/// The targets of the inline links `[text](target)` of a Markdown text.
fn links(md: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = md;
    while let Some(k) = rest.find("](") {
        let after = &rest[k + 2..];
        match after.find(')') {
            Some(end) => {
                out.push(after[..end].trim().to_string());
                rest = &after[end..];
            }
            None => break,
        }
    }
    out
}

/// `path` with `.` and `..` resolved lexically; `None` when it climbs out
/// of where it started.
fn normalise(path: &Path) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    return None;
                }
            }
            Component::Normal(s) => out.push(s),
            _ => return None,
        }
    }
    Some(out)
}

#[test]
fn no_file_names_the_folder_outside_the_repository() {
    let needle = concat!("..", "/shared");
    let bad: Vec<String> = text_files()
        .into_iter()
        .filter(|(_, text)| text.contains(needle))
        .map(|(p, _)| p.display().to_string())
        .collect();
    assert!(
        bad.is_empty(),
        "these files name {needle}, which a fresh clone lacks (link docs/model.md instead): {}",
        bad.join(", ")
    );
}

#[test]
fn every_relative_markdown_link_names_a_file_of_the_repository() {
    let root = Path::new(ROOT);
    let mut bad = Vec::new();
    for (path, text) in text_files() {
        if path.extension().is_none_or(|x| x != "md") {
            continue;
        }
        for target in links(&text) {
            let file = target.split('#').next().unwrap_or("");
            if file.is_empty() || file.contains("://") || file.starts_with("mailto:") {
                continue;
            }
            let inside = normalise(&path.parent().unwrap().join(file));
            if !inside.is_some_and(|p| root.join(p).exists()) {
                bad.push(format!("{}: ({target})", path.display()));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "links to files outside the repository or missing: {}",
        bad.join(", ")
    );
}

#[test]
fn the_checks_see_what_they_look_for() {
    assert_eq!(
        links("see [a](docs/a.md) and [b](../b.md#x), (c)"),
        ["docs/a.md", "../b.md#x"]
    );
    assert_eq!(
        normalise(Path::new("docs/../README.md")).unwrap(),
        Path::new("README.md")
    );
    assert_eq!(normalise(Path::new("docs/../../x")), None);
    // This repository's own guide is found, and model.md with it.
    let files = text_files();
    assert!(files.iter().any(|(p, _)| p == Path::new("docs/model.md")));
    assert!(!files.iter().any(|(p, _)| p.starts_with("target")));
}
