//! Times the precomputation of the procedural sky at the default settings (`cargo run
//! --release -p tessera-ibl --example precompute`).
fn main() {
    let src = tessera_ibl::Equirect::procedural(1024);
    let s = tessera_ibl::Settings::default();
    for _ in 0..3 {
        let t = std::time::Instant::now();
        let e = tessera_ibl::Environment::build(&src, &s);
        println!(
            "{:?}: {:.0} ms ({} levels)",
            s,
            t.elapsed().as_secs_f64() * 1e3,
            e.cube.levels.len()
        );
    }
}
