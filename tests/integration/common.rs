//! Helpers shared by the tests that compare a model file with an independent simulation.

use impactcert::model::Model;
use serde_json::Value;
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

/// One return of the puck from the physics (independent of the model file): the bar through
/// the origin and the impact point at angle θ = atan2(z, x), Newton's law on the normal
/// component relative to the bar's normal velocity u₂ (tangential kept), then free flight
/// under gravity 1 for the time u₁; Err if the impact is not physical or the flight leaves the
/// plane [0, 2x*] × [−h/2, 3h/2].
pub fn puck_return(
    w: [f64; 4],
    u: [f64; 2],
    alpha: f64,
    xs: f64,
    h: f64,
) -> Result<[f64; 4], String> {
    let [x, z, xd, zd] = w;
    let th = z.atan2(x);
    let (c, s) = (th.cos(), th.sin());
    let (vt, vn) = (c * xd + s * zd, c * zd - s * xd);
    if vn - u[1] >= 0.0 || vn.is_nan() {
        return Err("the puck does not approach the bar".into());
    }
    let vn = -alpha * vn + (1.0 + alpha) * u[1];
    let (xd, zd) = (c * vt - s * vn, s * vt + c * vn);
    let t = u[0];
    if t <= 0.0 || t.is_nan() {
        return Err("no positive flight time".into());
    }
    let ta = zd.clamp(0.0, t);
    let apex = z + zd * ta - ta * ta / 2.0;
    let (x2, z2) = (x + xd * t, z + zd * t - t * t / 2.0);
    if apex > 1.5 * h || x2 > 2.0 * xs || x2 <= 0.0 || z2 < -h / 2.0 {
        return Err(format!(
            "the flight leaves the plane at ({x2}, {z2}), apex {apex}"
        ));
    }
    Ok([x2, z2, xd, zd - t])
}

/// A certificate's number (a JSON number or a decimal string).
pub fn f(v: &Value) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| v.as_str().unwrap().parse().unwrap())
}

/// A certificate's matrix.
pub fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| r.as_array().unwrap().iter().map(f).collect())
        .collect()
}

/// ‖Lᵀz‖ for a lower-triangular L.
pub fn norm_lt(l: &[Vec<f64>], z: &[f64]) -> f64 {
    (0..z.len())
        .map(|j| (0..z.len()).map(|i| l[i][j] * z[i]).sum::<f64>().powi(2))
        .sum::<f64>()
        .sqrt()
}

/// z with Lᵀz = y (back substitution, Lᵀ upper triangular).
pub fn solve_lt(l: &[Vec<f64>], y: &[f64]) -> Vec<f64> {
    let n = y.len();
    let mut z = vec![0.0; n];
    for i in (0..n).rev() {
        let s: f64 = (i + 1..n).map(|k| l[k][i] * z[k]).sum();
        z[i] = (y[i] - s) / l[i][i];
    }
    z
}

/// A finished `impactcert` process.
#[derive(Debug)]
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Run {
    /// The `--format json` report.
    pub fn json(&self) -> Value {
        serde_json::from_str(&self.stdout)
            .unwrap_or_else(|e| panic!("report is not JSON ({e}): {}", self.stdout))
    }

    /// No panic, and the exit code expected.
    pub fn expect(self, code: i32) -> Self {
        assert!(
            !self.stderr.contains("panicked"),
            "impactcert panicked: {}",
            self.stderr
        );
        assert_eq!(
            self.code, code,
            "exit code; stdout:\n{}\nstderr:\n{}",
            self.stdout, self.stderr
        );
        self
    }
}

/// Runs the `impactcert` binary with `args` and waits for it.
pub fn impactcert(args: &[&str]) -> Run {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_impactcert"))
        .args(args)
        .output()
        .expect("impactcert runs");
    Run {
        code: out
            .status
            .code()
            .expect("impactcert exited (not killed by a signal)"),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}
