//! A 50-point sine sweep of fig12 (0.2 Hz to 4 ω_m, Q15 = 0.0231): the points in parallel on
//! rayon's pool against the same points one after another on a one-thread pool.
//!
//! `cargo bench --bench sweep -- --sample-size 10 --warm-up-time 1`. Skipped when
//! patches/fig12.patch does not exist; `ANALOG_SWEEP_PATCH=FILE` sweeps another patch with
//! the same channels (zdot_in_s → xdot_in_s) and pot Q15; `ANALOG_SWEEP_Q15=0` sweeps with
//! the control off (the longest settling: 47 M steps).

use analog::analysis::sweep::{self, Plan};
use analog::compiler::compile;
use analog::setup::{PotRange, Request, Setup};
use analog::source::SourceFile;
use criterion::{criterion_group, criterion_main, Criterion};
use std::path::PathBuf;
use std::time::Instant;

fn bench(c: &mut Criterion) {
    let path = std::env::var_os("ANALOG_SWEEP_PATCH")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("patches/fig12.patch"));
    let Ok(text) = std::fs::read_to_string(&path) else {
        eprintln!("sweep bench skipped: {} does not exist yet", path.display());
        return;
    };
    let compiled =
        compile(&SourceFile::new(path.display().to_string(), text)).expect("the patch compiles");
    let q15: f64 = std::env::var("ANALOG_SWEEP_Q15")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(0.0231);
    let request = Request {
        pots: vec![("Q15".into(), q15)],
        ..Request::default()
    };
    let setup =
        Setup::stepping(&compiled, &request, PotRange::Machine).expect("the patch has pot Q15");
    let plan =
        Plan::new(&compiled, &setup, "zdot_in_s", "xdot_in_s", None).expect("fig12's channels");
    let w_m = 30.0 / (2.0 * std::f64::consts::PI);
    let freqs = sweep::frequencies(0.2, 4.0 * w_m, 50, false).unwrap();
    plan.check(&freqs).unwrap();

    let start = Instant::now();
    let points = sweep::sweep(&plan, &freqs, &|| {}).unwrap();
    let problem: f64 = points.iter().map(|p| p.time).sum();
    let steps: usize = points.iter().map(|p| p.steps).sum();
    eprintln!(
        "{} (Q15 = {q15}): 50 points, {problem:.0} s of problem time, {steps} steps, {} threads, one sweep {:.3} s",
        path.display(),
        rayon::current_num_threads(),
        start.elapsed().as_secs_f64()
    );

    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let mut group = c.benchmark_group("fig12 sweep, 50 points");
    group.sample_size(10);
    group.bench_function("parallel", |b| {
        b.iter(|| sweep::sweep(&plan, &freqs, &|| {}).unwrap())
    });
    group.bench_function("one after another", |b| {
        b.iter(|| one.install(|| sweep::sweep(&plan, &freqs, &|| {}).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
