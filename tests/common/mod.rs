#![allow(dead_code)]
//! Helpers shared by the tests that compare a model file with an independent simulation.

use impactcert::model::Model;
use std::path::Path;

/// The path of `models/NAME`.
pub fn model_path(name: &str) -> String {
    format!("{}/models/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// The model file `models/NAME`, read.
pub fn model(name: &str) -> Model {
    let text = std::fs::read_to_string(model_path(name)).expect("the model file");
    impactcert::model::file::read(&text).expect("the model reads")
}

/// A small deterministic generator (xorshift) for the random points.
pub struct Rng(pub u64);

impl Rng {
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The distance of s from the interval v (0 inside it).
pub fn distance(v: inari::Interval, s: f64) -> f64 {
    if v.contains(s) {
        0.0
    } else {
        (s - v.inf()).abs().min((s - v.sup()).abs())
    }
}

/// Every certificate in `dir` passes the independent checker.
pub fn check_all(dir: &Path) {
    let files: Vec<_> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|f| f.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    assert!(!files.is_empty());
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = impactcheck::run(
        files.iter().map(|f| f.as_os_str().to_owned()),
        &mut out,
        &mut err,
    );
    assert_eq!(
        code,
        0,
        "impactcheck: {}{}",
        String::from_utf8_lossy(&out),
        String::from_utf8_lossy(&err)
    );
}
