//! `cargo bench`: box tests per second of each claim and the wall time of
//! `impactcert verify --alpha-range 0,0.3333` and `0,0.333332` (the same measurement as
//! `impactcert bench`).

fn main() {
    let (reference, near_third) = impactcert::bench::measure(3);
    let threads = rayon::current_num_threads();
    print!(
        "{}",
        impactcert::bench::text(&reference, &near_third, threads)
    );
}
