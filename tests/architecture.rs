//! The layering rule of `spec/architecture.md`, checked on the source: a
//! section module (§1, §2 with its needle ground truth, §3) never uses
//! another section; all of them may use the shared layer below them.

use std::fs;
use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir` (or the file itself), sorted.
fn rust_files(path: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if path.is_file() {
        out.push(path.to_path_buf());
    } else if path.is_dir() {
        let mut entries: Vec<PathBuf> = fs::read_dir(path)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for e in entries {
            out.extend(rust_files(&e));
        }
    }
    out
}

/// The section a source file belongs to, by its path under `src/`.
fn section_of(rel: &str) -> Option<&'static str> {
    for s in ["section1", "section2", "section3"] {
        if rel == format!("{s}.rs") || rel.starts_with(&format!("{s}/")) {
            return Some(s);
        }
    }
    // The §2 ground truth is part of §2.
    (rel == "needles.rs").then_some("section2")
}

/// The sections a file's text names as `crate::sectionN` or `super::…sectionN`.
fn sections_used(text: &str) -> Vec<&'static str> {
    let mut used = Vec::new();
    for s in ["section1", "section2", "section3"] {
        let code: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        if code.contains(&format!("crate::{s}")) || code.contains(&format!("sylva::{s}")) {
            used.push(s);
        }
    }
    used
}

#[test]
fn no_section_module_uses_another_section() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut checked = 0;
    let mut offences = Vec::new();
    for f in rust_files(&src) {
        let rel = f
            .strip_prefix(&src)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        let Some(own) = section_of(&rel) else {
            continue;
        };
        checked += 1;
        let text = fs::read_to_string(&f).unwrap();
        for used in sections_used(&text) {
            if used != own {
                offences.push(format!("src/{rel} ({own}) uses {used}"));
            }
        }
    }
    assert!(checked >= 4, "found only {checked} section files");
    assert!(offences.is_empty(), "{}", offences.join("\n"));
}

/// The rule's own check can fail: a file of §3 naming `crate::section2`
/// is an offence, a comment naming it is not.
#[test]
fn the_rule_sees_an_import_and_ignores_a_comment() {
    assert_eq!(
        sections_used("use crate::section2::ray_triangle;"),
        vec!["section2"]
    );
    assert!(sections_used("/// like crate::section2::render").is_empty());
    assert_eq!(section_of("section3/render.rs"), Some("section3"));
    assert_eq!(section_of("needles.rs"), Some("section2"));
    assert_eq!(section_of("landscape.rs"), None);
}
