//! Smooth nonlinear patches, 10⁵ RK4 steps each (dt = 1e-3, 100 s, every lamp watched, a
//! sample every 10 steps): the kernel (the linear part as CSR rows, the functions between
//! them) against the same program stepped op by op (`Program::without_kernel`) and a plain
//! hand-written RK4 of the same ODE in volts.
//!
//!     cargo bench --bench nonlinear -- --warm-up-time 1 --measurement-time 3

use analog::compiler::compile;
use analog::setup::{PotRange, Request, Setup};
use analog::solver::{solve, Discard};
use analog::source::SourceFile;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::f64::consts::PI;

const STEPS: usize = 100_000;
const DT: f64 = 1e-3;

/// Classic RK4 of a two-state ODE, states in locals; the final state.
#[inline(always)]
fn rk4(f: impl Fn(f64, f64) -> (f64, f64), mut a: f64, mut b: f64, h: f64, n: usize) -> [f64; 2] {
    for _ in 0..n {
        let (k1a, k1b) = f(a, b);
        let (k2a, k2b) = f(a + 0.5 * h * k1a, b + 0.5 * h * k1b);
        let (k3a, k3b) = f(a + 0.5 * h * k2a, b + 0.5 * h * k2b);
        let (k4a, k4b) = f(a + h * k3a, b + h * k3b);
        a += h / 6.0 * (k1a + 2.0 * (k2a + k3a) + k4a);
        b += h / 6.0 * (k1b + 2.0 * (k2b + k3b) + k4b);
    }
    [a, b]
}

/// Van der Pol in volts (patches/examples/vanderpol.patch): A01 = −V, A02 = X.
fn hand_vdp(n: usize) -> [f64; 2] {
    rk4(
        |a1, a2| (a1 - 6.25e-4 * a2 * a2 * a1 + 0.8 * a2, -1.25 * a1),
        0.0,
        80.0,
        DT,
        n,
    )
}

/// The pendulum in volts (patches/examples/pendulum.patch): A01 = Ω, A02 = Θ.
fn hand_pendulum(n: usize) -> [f64; 2] {
    rk4(
        |w, th| (-100.0 * (PI * th / 100.0).sin(), 4.0 * w),
        0.0,
        50.0,
        DT,
        n,
    )
}

fn bench(c: &mut Criterion) {
    for (name, hand) in [
        ("vanderpol", hand_vdp as fn(usize) -> [f64; 2]),
        ("pendulum", hand_pendulum),
    ] {
        let path = format!("patches/examples/{name}.patch");
        let file = SourceFile::load(std::path::Path::new(&path)).expect("the example");
        let mut compiled = compile(&file).expect("it compiles");
        let request = Request {
            time: Some(STEPS as f64 * DT),
            dt: Some(DT),
            interval: Some(10.0 * DT),
            ..Default::default()
        };
        let setup = Setup::new(&compiled, &request, PotRange::Machine).expect("its settings");
        setup.apply(&mut compiled).expect("applies");
        let kernel = compiled.program.clone();
        assert!(kernel.has_kernel(), "{name} has a kernel");
        let ops = kernel.without_kernel();
        let cfg = *setup.config();
        // All three are the same RK4.
        let (a, b) = (solve(&kernel, &cfg, &mut Discard), hand(STEPS));
        assert_eq!(a.steps, STEPS);
        for (x, y) in a.state.iter().zip(&b) {
            assert!(
                (x - y).abs() < 1e-8 * y.abs().max(1.0),
                "{name}: {x} vs {y}"
            );
        }
        let mut g = c.benchmark_group(format!("{name}_1e5_steps"));
        g.sample_size(10);
        g.bench_function("kernel", |b| {
            b.iter(|| black_box(solve(&kernel, &cfg, &mut Discard).steps))
        });
        g.bench_function("op_list", |b| {
            b.iter(|| black_box(solve(&ops, &cfg, &mut Discard).steps))
        });
        g.bench_function("hand_rk4", |b| b.iter(|| black_box(hand(black_box(STEPS)))));
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
