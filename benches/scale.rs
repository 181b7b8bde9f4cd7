//! Compile time and per-step run time against patch size: lag chains of 100 to 100 000
//! elements (tests/it/scale.rs checks their results). The growth should be linear: see the
//! table and the log-log slope in docs/robustness.md.
//!
//!     cargo bench --bench scale -- --warm-up-time 1 --measurement-time 3
//!
//! `SCALE_MEMORY=100000 cargo bench --bench scale` instead compiles and runs one size once
//! and prints the process's peak resident memory (run it once per size: the peak only grows).

use analog::compiler::compile;
use analog::solver::{self, Discard, Method, RunConfig};
use analog::source::SourceFile;
use analog::Program;
use criterion::{black_box, criterion_group, BenchmarkId, Criterion, Throughput};
use std::fmt::Write;

const SIZES: [usize; 4] = [100, 1_000, 10_000, 100_000];

/// Steps per measured run: enough that the run's setup — composing the folded step, about 1 %
/// of a run at 10 000 elements (`run_1_rk4_step` measures it) — does not count: the goal is the
/// cost per element-step.
const STEPS: usize = 1000;
const DT: f64 = 1e-3;

/// A chain of first-order lags of `elements` + 1 elements (an integrator and a pot per stage,
/// and the pot that feeds stage 1): the same patch as tests/it/scale.rs.
fn lag_chain(elements: usize) -> String {
    let stages = elements / 2;
    let mut s = String::with_capacity(stages * 48 + 64);
    s.push_str("run time=0.1 dt=1e-3\npot P0 0.5 <- +REF\n");
    for i in 1..=stages {
        let prev = if i == 1 {
            "P0".to_string()
        } else {
            format!("A{}", i - 1)
        };
        writeln!(s, "integrator A{i} <- {prev}, Q{i}").unwrap();
        writeln!(s, "pot Q{i} 0.5 <- A{i}").unwrap();
    }
    s
}

fn prepared(file: &SourceFile) -> Program {
    // `compile` prepares the program (pots folded, loops solved).
    compile(file).expect("the lag chain compiles").program
}

fn config(steps: usize) -> RunConfig {
    RunConfig {
        time: steps as f64 * DT,
        dt: DT,
        every: usize::MAX,
        method: Method::Rk4,
    }
}

fn sample_size(elements: usize) -> usize {
    if elements >= 10_000 {
        10
    } else {
        30
    }
}

fn compile_time(c: &mut Criterion) {
    let mut g = c.benchmark_group("compile");
    for n in SIZES {
        let file = SourceFile::new("chain.patch", lag_chain(n));
        g.sample_size(sample_size(n));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &file, |b, file| {
            b.iter(|| compile(black_box(file)).expect("compiles"))
        });
    }
    g.finish();
}

fn step_time(c: &mut Criterion) {
    for (name, steps) in [("run_1000_rk4_steps", STEPS), ("run_1_rk4_step", 1)] {
        let mut g = c.benchmark_group(name);
        for n in SIZES {
            let program = prepared(&SourceFile::new("chain.patch", lag_chain(n)));
            g.sample_size(sample_size(n));
            g.throughput(Throughput::Elements(n as u64));
            g.bench_with_input(BenchmarkId::from_parameter(n), &program, |b, p| {
                b.iter(|| {
                    let r = solver::solve(black_box(p), &config(steps), &mut Discard);
                    assert_eq!(r.steps, steps);
                    r.state[0]
                })
            });
        }
        g.finish();
    }
}

/// The same chain hand-written: `stages` lags x_i' = −(x_{i−1} + 0.5·x_i), fed by 0.5 × REF,
/// RK4 over plain vectors — the baseline of the per element-step cost.
fn hand_chain(stages: usize, reference: f64, steps: usize) -> f64 {
    let f = |x: &[f64], d: &mut [f64]| {
        let mut prev = 0.5 * reference;
        for (d, &x) in d.iter_mut().zip(x) {
            *d = -(prev + 0.5 * x);
            prev = x;
        }
    };
    let (h, h2, h6) = (DT, 0.5 * DT, DT / 6.0);
    let mut x = vec![0.0; stages];
    let mut tmp = vec![0.0; stages];
    let mut k: [Vec<f64>; 4] = std::array::from_fn(|_| vec![0.0; stages]);
    for _ in 0..steps {
        f(&x, &mut k[0]);
        for ((t, x), k) in tmp.iter_mut().zip(&x).zip(&k[0]) {
            *t = x + h2 * k;
        }
        f(&tmp, &mut k[1]);
        for ((t, x), k) in tmp.iter_mut().zip(&x).zip(&k[1]) {
            *t = x + h2 * k;
        }
        f(&tmp, &mut k[2]);
        for ((t, x), k) in tmp.iter_mut().zip(&x).zip(&k[2]) {
            *t = x + h * k;
        }
        f(&tmp, &mut k[3]);
        for (i, x) in x.iter_mut().enumerate() {
            *x += h6 * (k[0][i] + 2.0 * (k[1][i] + k[2][i]) + k[3][i]);
        }
    }
    x[0]
}

fn hand_step_time(c: &mut Criterion) {
    let mut g = c.benchmark_group("hand_written_1000_rk4_steps");
    for n in SIZES {
        g.sample_size(sample_size(n));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            b.iter(|| hand_chain(black_box(n / 2), 100.0, STEPS))
        });
    }
    g.finish();
}

/// Peak resident memory (VmHWM) of this process, in KiB.
fn peak_kib() -> u64 {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
        .unwrap_or(0)
}

fn memory(n: usize) {
    let before = peak_kib();
    let text = lag_chain(n);
    let bytes = text.len();
    let file = SourceFile::new("chain.patch", text);
    let t = std::time::Instant::now();
    let program = prepared(&file);
    let compiled_in = t.elapsed();
    let t = std::time::Instant::now();
    let r = solver::solve(&program, &config(STEPS), &mut Discard);
    let ran_in = t.elapsed();
    let peak = peak_kib();
    println!(
        "elements {n}: patch {bytes} bytes, compile {compiled_in:.2?}, {} steps {ran_in:.2?}, \
         peak RSS {peak} KiB ({} KiB before), {:.0} bytes/element over the start",
        r.steps,
        before,
        (peak - before) as f64 * 1024.0 / n as f64
    );
}

criterion_group!(benches, compile_time, step_time, hand_step_time);

fn main() {
    if let Some(n) = std::env::var("SCALE_MEMORY")
        .ok()
        .and_then(|v| v.parse().ok())
    {
        memory(n);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
