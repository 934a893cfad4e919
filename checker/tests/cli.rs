//! The binary's exit codes on inputs that need no prover: usage, unreadable, empty, malformed.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_impactcheck")).args(args).output().unwrap();
    let s = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.code().unwrap_or(-1), s(&out.stdout), s(&out.stderr))
}

#[test]
fn usage_and_unreadable_files() {
    let (code, out, _) = run(&["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("Exit codes"));
    assert_eq!(run(&[]).0, 2);
    assert_eq!(run(&["--frobnicate"]).0, 2);
    let (code, _, err) = run(&["/nonexistent/certificate.json"]);
    assert_eq!(code, 2);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert_eq!(run(&["/"]).0, 2, "a directory");
}

#[test]
fn empty_and_malformed_files() {
    let dir = std::env::temp_dir().join(format!("impactcheck-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, body) in [
        ("empty.json", ""),
        ("garbage.json", "{\"format_version\": 1, "),
        ("v2.json", "{\"format_version\": 2}"),
    ] {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        let (code, _, err) = run(&[p.to_str().unwrap()]);
        assert_eq!(code, 2, "{name}: {err}");
        assert_eq!(err.lines().count(), 1, "{name}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
