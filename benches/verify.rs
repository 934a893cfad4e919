//! `cargo bench`: boxes per second of each claim and the wall time of
//! `impactcert verify --alpha-range 0,0.3333` (same measurement as `impactcert bench`).

fn main() {
    let (claims, total) = impactcert::bench::measure(3);
    for c in &claims {
        println!(
            "{:<12} {:>10} boxes {:>10.4} s {:>14.0} boxes/s",
            c.name.as_str(),
            c.boxes,
            c.seconds,
            c.boxes as f64 / c.seconds.max(1e-9)
        );
    }
    println!("verify --alpha-range 0,0.3333 wall time: {total:.3} s");
}
