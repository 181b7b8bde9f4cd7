//! fig13 for 10 s of problem time at dt = 1e-4 (100 000 RK4 steps, every lamp watched, the
//! recorder every 10 steps): the emulator against a hand-written RK4 of the same physical
//! equations (RECONSTRUCTION.md). The baseline is the folded form — every constant product
//! folded into one coefficient before the loop, the states in locals, no divisions: what a user
//! would hand-code to go fast. The literal form (divisions left in) is kept for comparison.
//!
//!     cargo bench --bench fig13 -- --warm-up-time 1 --measurement-time 3
//!
//! Before criterion's groups it prints the emulator and the folded baseline run by turns, each
//! at its fastest of 40 runs, and their ratio.

use analog::compiler::compile;
use analog::setup::{PotRange, Request, Setup};
use analog::simulate::run_single_op;
use analog::solver::Discard;
use analog::source::SourceFile;
use criterion::{black_box, criterion_group, criterion_main, Criterion};

#[path = "hand/fig13.rs"]
mod hand;
use hand::{hand_folded, hand_written};

fn bench(c: &mut Criterion) {
    // The two hand-written forms are the same RK4.
    let (lit, fold) = (
        hand_written(23.1, 1e-4, 20_000),
        hand_folded(23.1, 1e-4, 20_000),
    );
    for (a, b) in lit.iter().zip(&fold) {
        assert!(
            (a - b).abs() <= 1e-9 * a.abs().max(1e-6),
            "{lit:?} vs {fold:?}"
        );
    }
    let file =
        SourceFile::load(std::path::Path::new("patches/fig13.patch")).expect("patches/fig13.patch");
    let compiled = compile(&file).expect("fig13 compiles");
    let request = Request {
        pots: vec![("Q15".into(), 0.231)],
        time: Some(10.0),
        dt: Some(1e-4),
        ..Default::default()
    };
    let settings = Setup::new(&compiled, &request, PotRange::Machine).expect("fig13's settings");
    let emulator = || {
        let mut c = compiled.clone();
        run_single_op(&mut c, &settings, &mut Discard)
            .unwrap()
            .steps
    };
    // On a shared virtual machine a neighbour's burst lands on one function's samples and not
    // the other's: the two, run by turns, each at its fastest, are the steadier ratio.
    let (mut best_emulator, mut best_hand) = (f64::INFINITY, f64::INFINITY);
    for k in 0..60 {
        if k < 20 {
            // Warm-up: neither is timed.
            black_box(emulator());
            black_box(hand_folded(black_box(23.1), black_box(1e-4), 100_000));
            continue;
        }
        let t = std::time::Instant::now();
        black_box(emulator());
        best_emulator = best_emulator.min(t.elapsed().as_secs_f64());
        let t = std::time::Instant::now();
        black_box(hand_folded(black_box(23.1), black_box(1e-4), 100_000));
        best_hand = best_hand.min(t.elapsed().as_secs_f64());
    }
    eprintln!(
        "by turns, fastest of 40: emulator {:.3} ms, hand_folded_rk4 {:.3} ms, ratio {:.3}",
        best_emulator * 1e3,
        best_hand * 1e3,
        best_emulator / best_hand
    );
    let mut g = c.benchmark_group("fig13_10s_dt1e-4");
    g.sample_size(20);
    g.bench_function("emulator", |b| b.iter(|| black_box(emulator())));
    g.bench_function("emulator_recording", |b| {
        b.iter(|| {
            let mut c = compiled.clone();
            black_box(
                analog::simulate::run(&mut c, &settings)
                    .unwrap()
                    .trace
                    .len(),
            )
        })
    });
    g.bench_function("hand_folded_rk4", |b| {
        b.iter(|| black_box(hand_folded(black_box(23.1), black_box(1e-4), 100_000)))
    });
    g.bench_function("hand_literal_rk4", |b| {
        b.iter(|| black_box(hand_written(black_box(23.1), 1e-4, 100_000)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
