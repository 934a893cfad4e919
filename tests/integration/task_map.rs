//! `impactcert puck --sweep`: a map of the task plane made of certified cells. Every cell gets
//! its certificate, which the independent checker re-validates; the cells cover the ranges
//! exactly; an under-budgeted cell is undecided, not dropped; and a certified cell's contracting
//! ellipsoids hold for the puck simulated from the physics at random task points of the cell.

use crate::common::{check_all, f, impactcert, matrix, norm_lt, puck_return, solve_lt, Rng};
use impactcert::cover::{decode, Boxd};
use serde_json::Value;
use std::path::Path;

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir_in(env!("CARGO_TARGET_TMPDIR")).unwrap()
}

/// `impactcert puck --sweep …` into `dir`: exit code, JSON report (if any) and stderr.
fn sweep(dir: &Path, args: &[&str]) -> (i32, Value, String) {
    let out = dir.to_str().unwrap();
    let r = impactcert(&[&["puck"], args, &["-q", "--format", "json", "--out", out]].concat());
    let report = serde_json::from_str(&r.stdout).unwrap_or(Value::Null);
    (r.code, report, r.stderr)
}

fn cells(report: &Value) -> &Vec<Value> {
    report["cells"].as_array().expect("cells")
}

fn side(c: &Value, d: usize) -> (f64, f64) {
    (f(&c["parameters"][d][0]), f(&c["parameters"][d][1]))
}

/// A 2 × 2 map of the closed loop's spectrum: four certified cells, one certificate each
/// (re-validated by `impactcheck`), the cells' boxes tiling the α and x* ranges with shared
/// edges, and a PNG map.
#[test]
fn every_cell_of_a_map_is_certified_and_rechecked() {
    let dir = tempdir();
    let map = dir.path().join("map.png");
    let (code, report, err) = sweep(
        dir.path(),
        &[
            "--sweep",
            "2,2",
            "--alpha",
            "0.69921875,0.703125",
            "--x",
            "11,11.015625",
            "--claims",
            "spectrum",
            "--map",
            map.to_str().unwrap(),
        ],
    );
    assert_eq!(code, 0, "{err}");
    let cs = cells(&report);
    assert_eq!(cs.len(), 4);
    let mut files: Vec<&str> = cs
        .iter()
        .map(|c| c["certificate"].as_str().unwrap())
        .collect();
    for (c, file) in cs.iter().zip(&files) {
        assert_eq!(c["status"], "certified");
        assert!(Path::new(file).exists());
    }
    files.sort();
    files.dedup();
    assert_eq!(files.len(), 4, "one certificate per cell");
    // Row-major, α slowest: the ranges are covered with shared edges.
    let a: Vec<(f64, f64)> = [0, 2].iter().map(|&k| side(&cs[k], 0)).collect();
    let x: Vec<(f64, f64)> = [0, 1].iter().map(|&k| side(&cs[k], 1)).collect();
    assert_eq!((a[0].0, a[0].1, a[1].1), (0.69921875, a[1].0, 0.703125));
    assert_eq!((x[0].0, x[0].1, x[1].1), (11.0, 11.0078125, 11.015625));
    assert_eq!(x[1].0, 11.0078125);
    assert_eq!(side(&cs[1], 0), a[0]);
    assert_eq!(side(&cs[2], 1), x[0]);
    assert_eq!(side(&cs[3], 0), a[1]);
    assert_eq!(side(&cs[3], 1), x[1]);
    let png = std::fs::read(&map).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    std::fs::remove_file(&map).unwrap();
    check_all(dir.path());
}

/// A shard takes every N-th cell: shard 2/2 of a 2 × 1 map proves only the second.
#[test]
fn a_shard_proves_its_share_of_the_cells() {
    let dir = tempdir();
    let (code, report, err) = sweep(
        dir.path(),
        &[
            "--sweep",
            "2,1",
            "--alpha",
            "0.69921875,0.703125",
            "--claims",
            "spectrum",
            "--shard",
            "2/2",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let cs = cells(&report);
    assert_eq!(cs.len(), 1);
    assert_eq!(side(&cs[0], 0).1, 0.703125);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    check_all(dir.path());
}

/// The task-point command over a box places its gain as a sweep's cell does, at the box's centre
/// point: `puck` over a range and a 1 × 1 sweep of that range write the same certificate.
#[test]
fn a_range_gets_the_gain_of_its_one_cell_map() {
    let (one, whole) = (tempdir(), tempdir());
    let range = [
        "--alpha",
        "0.6975,0.7025",
        "--x",
        "10.95,11.05",
        "--claims",
        "spectrum",
    ];
    let (code, report, err) = sweep(one.path(), &[&["--sweep", "1,1"][..], &range].concat());
    assert_eq!(code, 0, "{err}");
    let cell = cells(&report)[0]["certificate"]
        .as_str()
        .unwrap()
        .to_string();
    let (code, _, err) = sweep(whole.path(), &range);
    assert_eq!(code, 0, "{err}");
    let name = Path::new(&cell).file_name().unwrap();
    let (a, b) = (
        std::fs::read(&cell).unwrap(),
        std::fs::read(whole.path().join(name)).unwrap(),
    );
    assert!(
        a == b,
        "the range's certificate differs from its one-cell map's"
    );
}

/// Cells whose tile budget is too small are undecided, with the limit named, and their
/// certificates are valid: the checker accepts a certificate of an undecided claim.
#[test]
fn an_under_budgeted_cell_is_undecided() {
    let dir = tempdir();
    let (code, report, err) = sweep(
        dir.path(),
        &[
            "--sweep",
            "1,2",
            "--x",
            "10,12",
            "--claims",
            "spectrum",
            "--max-tiles",
            "16",
        ],
    );
    assert_eq!(code, 3, "{err}");
    for c in cells(&report) {
        assert_eq!(c["status"], "undecided");
        assert!(c["zdot_halfwidth_percent"].is_null());
        let reason = c["reason"].as_str().unwrap();
        assert!(reason.contains("spectrum: undecided"), "{reason}");
        assert!(reason.contains("raise --max-tiles"), "{reason}");
    }
    check_all(dir.path());
}

/// Bad sweeps are usage errors (exit 2, nothing written), and so is a sweep one of whose cells
/// would overwrite the certificate of a different request — refused before any cell is proved.
#[test]
fn bad_sweeps_are_refused_before_anything_is_proved() {
    let dir = tempdir();
    for (args, says) in [
        (vec!["--sweep", "0,2", "--x", "10,12"], "cell counts"),
        (vec!["--sweep", "2"], "expected NA,NX"),
        (vec!["--sweep", "2,1"], "need a range --alpha LO,HI"),
        (vec!["--sweep", "1,1", "--map", "m.txt"], ".svg or .png"),
        (
            vec!["--sweep", "1,1", "--alpha-range", "0.6,0.7"],
            "cannot be used with",
        ),
        (
            vec!["--sweep", "1,1", "--map", "/nonexistent/dir/m.png"],
            "cannot write there",
        ),
        (
            vec!["--sweep", "2,1", "--alpha", "0.6,0.7", "--shard", "3/3"],
            "no cell",
        ),
        (vec!["--sweep", "1,1", "--jobs", "0"], "--jobs"),
    ] {
        let (code, _, err) = sweep(dir.path(), &args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    // The second cell's file holds something else: nothing is proved, the first cell included.
    let second = dir
        .path()
        .join("puck_alpha-0.7-0.71_xs-11_h-31_spectrum.json");
    std::fs::write(&second, "{}").unwrap();
    let (code, _, err) = sweep(
        dir.path(),
        &[
            "--sweep",
            "2,1",
            "--alpha",
            "0.69,0.71",
            "--claims",
            "spectrum",
        ],
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("different request"), "{err}");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
}

/// A certified cell at the seed's experiment, x* ∈ [11, 11.01]: the figure is reported, the
/// certificate re-checks, and for 40 random task points of every tile, the puck simulated from
/// the physics with the tile's gain, started on its ellipsoid's boundary and on the ż
/// half-width's ends, makes a physical return in the plane that lands inside λ times the
/// ellipsoid.
#[test]
fn a_certified_cell_holds_in_simulation() {
    let dir = tempdir();
    let (code, report, err) = sweep(
        dir.path(),
        &[
            "--sweep",
            "1,1",
            "--x",
            "11,11.01",
            "--claims",
            "containment",
            "--max-boxes",
            "20000",
            // Two tiles of width 0.005 (not the 16 forced ones): the test's time is the tiles'.
            "--min-tile-width",
            "0.01",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let cell = &cells(&report)[0];
    assert_eq!(cell["status"], "certified");
    let pct = f(&cell["zdot_halfwidth_percent"]);
    assert!(pct > 0.1, "{pct}");
    check_all(dir.path());
    let cert: Value =
        serde_json::from_slice(&std::fs::read(cell["certificate"].as_str().unwrap()).unwrap())
            .unwrap();
    let claim = &cert["claims"][0];
    assert_eq!(claim["name"], "containment");
    let root: Vec<(f64, f64)> = claim["tiles"]["root"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| (f(&s[0]), f(&s[1])))
        .collect();
    let tiles: Vec<Boxd> = decode(&Boxd::new(&root), claim["tiles"]["tree"].as_str().unwrap())
        .unwrap()
        .into_iter()
        .filter(|(_, l)| *l != b's')
        .map(|(b, _)| b)
        .collect();
    let records = claim["tiles"]["records"].as_array().unwrap();
    assert_eq!(tiles.len(), records.len());
    // The tiles are split along x*; `inspect` shows their union as one range.
    assert!(tiles.len() > 1 && tiles.iter().all(|t| t.lo[1] != 11.0 || t.hi[1] < 11.01));
    let shown = impactcert(&["inspect", cell["certificate"].as_str().unwrap()])
        .expect(0)
        .stdout;
    assert!(
        shown.contains("certified on alpha = 0.7, xs ∈ [11, 11.01], h = 31\n"),
        "{shown}"
    );
    // One gain for the whole cell, and the reported figure is the least of the tiles' ż
    // half-widths in % of |ż*| = √(2h) (h's largest value in the tile).
    let gain = &records[0]["data"]["gain"];
    let least = tiles
        .iter()
        .zip(records)
        .map(|(t, rec)| {
            assert_eq!(&rec["data"]["gain"], gain, "one gain per cell");
            100.0 * f(&rec["data"]["half_widths"][3]) / (2.0 * t.hi[2]).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    assert!(
        pct <= least && pct >= least * (1.0 - 1e-6),
        "reported {pct}, least over the tiles {least}"
    );
    let mut rng = Rng(0x7a5c_ce11);
    for (tile, rec) in tiles.iter().zip(records) {
        let d = &rec["data"];
        let (l, r, lam, k) = (
            matrix(&d["L"]),
            f(&d["radius"]),
            f(&d["lambda"]),
            matrix(&d["gain"]),
        );
        let hz = f(&d["half_widths"][3]);
        for s in 0..40 {
            let (alpha, xs, h) = (
                rng.range(tile.lo[0], tile.hi[0]),
                rng.range(tile.lo[1], tile.hi[1]),
                rng.range(tile.lo[2], tile.hi[2]),
            );
            let zs = -(2.0 * h).sqrt();
            let (ws, us) = (
                [xs, 0.0, 0.0, zs],
                [-2.0 * zs, -(1.0 - alpha) * zs / (1.0 + alpha)],
            );
            let z: Vec<f64> = match s {
                0 => vec![0.0, 0.0, 0.0, hz * (1.0 - 1e-9)],
                1 => vec![0.0, 0.0, 0.0, -hz * (1.0 - 1e-9)],
                _ => {
                    let g: Vec<f64> = (0..4).map(|_| rng.range(-1.0, 1.0)).collect();
                    let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
                    let y: Vec<f64> = g.iter().map(|x| r * (1.0 - 1e-9) * x / norm).collect();
                    solve_lt(&l, &y)
                }
            };
            assert!(norm_lt(&l, &z) <= r, "the start is outside the ellipsoid");
            let w = [ws[0] + z[0], ws[1] + z[1], ws[2] + z[2], ws[3] + z[3]];
            let u: Vec<f64> = (0..2)
                .map(|i| us[i] + (0..4).map(|j| k[i][j] * z[j]).sum::<f64>())
                .collect();
            let next = puck_return(w, [u[0], u[1]], alpha, xs, h)
                .unwrap_or_else(|e| panic!("α = {alpha}, x* = {xs}: {e}"));
            let dz: Vec<f64> = (0..4).map(|i| next[i] - ws[i]).collect();
            let image = norm_lt(&l, &dz);
            assert!(
                image <= lam * r * (1.0 + 1e-7),
                "α = {alpha}, x* = {xs}: ‖Lᵀ(f(x) − w*)‖ = {image} > λr = {}",
                lam * r
            );
        }
    }
}
