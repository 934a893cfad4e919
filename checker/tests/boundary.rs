//! The independence boundary, enforced: the checker depends on rug, serde and serde_json only
//! (proptest for tests), and no checker source names the prover's crate.

use std::path::Path;

/// The dependency names of one `[section]` of a Cargo.toml, and whether the section exists.
fn section(toml: &str, name: &str) -> Option<Vec<String>> {
    let mut lines = toml.lines().skip_while(|l| l.trim() != format!("[{name}]"));
    lines.next()?;
    let deps = lines
        .take_while(|l| !l.trim_start().starts_with('['))
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|l| l.split('=').next().unwrap_or("").trim().to_string())
        .collect();
    Some(deps)
}

#[test]
fn only_rug_serde_and_serde_json() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let toml = std::fs::read_to_string(dir.join("Cargo.toml")).unwrap();
    assert_eq!(section(&toml, "dependencies").unwrap(), ["rug", "serde", "serde_json"]);
    assert_eq!(section(&toml, "dev-dependencies").unwrap_or_default(), ["proptest"]);
    let headers: Vec<&str> =
        toml.lines().filter(|l| l.trim_start().starts_with('[')).map(str::trim).collect();
    assert_eq!(
        headers,
        ["[package]", "[dependencies]", "[dev-dependencies]"],
        "no other sections (build or target dependencies, features)"
    );
    for line in toml.lines() {
        assert!(
            !line.contains("path") && !line.contains("git"),
            "no path or git dependency: {line}"
        );
    }
}

#[test]
fn no_source_names_the_prover() {
    let prover = concat!("impact", "cert");
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut stack = vec![dir.join("src"), dir.join("tests")];
    let mut files = 0;
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                let text = std::fs::read_to_string(&p).unwrap();
                assert!(!text.contains(prover), "{} mentions the prover crate", p.display());
                files += 1;
            }
        }
    }
    assert!(files >= 10);
}

#[test]
fn no_unsafe_code() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    for f in ["src/lib.rs", "src/main.rs"] {
        let text = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(text.contains("#![forbid(unsafe_code)]"), "{f}");
    }
}
