//! Helpers shared by the checker's mutation tests.

use serde_json::Value;
use std::path::PathBuf;
use std::process::Command;

/// Runs `impactcert ARGS --out DIR` into a fresh directory DIR (exit 0 or 1 expected) and
/// returns the one certificate it wrote, with the directory that holds it.
pub fn prove_one(args: &[&str]) -> (PathBuf, tempfile::TempDir) {
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_impactcert"))
        .args(args)
        .arg("--out")
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "prover {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(files.len(), 1, "{files:?}");
    (files.remove(0), dir)
}

/// Writes `v` with every object's keys in reverse order and odd whitespace: a certificate that
/// means the same and must still validate.
pub fn reversed_keys(v: &Value, out: &mut String) {
    match v {
        Value::Object(m) => {
            out.push_str("{\n\t");
            for (i, (k, x)) in m.iter().rev().enumerate() {
                if i > 0 {
                    out.push_str(" ,\r\n  ");
                }
                out.push_str(&serde_json::to_string(k).unwrap());
                out.push_str(" :\t");
                reversed_keys(x, out);
            }
            out.push_str("\n}");
        }
        Value::Array(a) => {
            out.push_str("[ ");
            for (i, x) in a.iter().enumerate() {
                if i > 0 {
                    out.push_str(",\n");
                }
                reversed_keys(x, out);
            }
            out.push_str(" ]");
        }
        x => out.push_str(&serde_json::to_string(x).unwrap()),
    }
}
