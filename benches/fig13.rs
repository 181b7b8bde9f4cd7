//! fig13 for 10 s of problem time at dt = 1e-4 (100 000 RK4 steps): the emulator against a
//! hand-written straight-line RK4 of the same physical equations (RECONSTRUCTION.md).

use analog::compiler::compile;
use analog::simulate::{run_into, Settings};
use analog::solver::Discard;
use analog::source::SourceFile;
use criterion::{black_box, criterion_group, criterion_main, Criterion};

const G: f64 = 386.09;
const WM2: f64 = 900.0;
const CM: f64 = 0.10;
const TAU_A: f64 = 0.40;
const TAU_B: f64 = 0.01;
const TAU: f64 = 1.0;
const C_A: f64 = 0.2544;
const C_F: f64 = 60.0;

/// States: w, ẇ, y, ẏ, and the lead network's lag state v (τ·v̇ = δ_a − v).
#[inline(always)]
fn f(s: &[f64; 5], zdd: f64, kc: f64) -> [f64; 5] {
    let [w, wd, y, yd, v] = *s;
    let xdd = -WM2 * w - CM * wd;
    let da = C_A * xdd;
    let delta = -kc * (da - v);
    let ydd = (delta / C_F - y - (TAU_A + TAU_B) * yd) / (TAU_A * TAU_B);
    [wd, xdd - zdd - ydd, yd, ydd, (da - v) / TAU]
}

/// Straight-line RK4, the 1 g step switching on at step 1000 (t = 0.1 s).
fn hand_written(kc: f64, dt: f64, steps: usize) -> [f64; 5] {
    let mut s = [0.0; 5];
    let add = |s: &[f64; 5], k: &[f64; 5], h: f64| std::array::from_fn(|i| s[i] + h * k[i]);
    for n in 0..steps {
        let zdd = if n >= 1000 { G } else { 0.0 };
        let k1 = f(&s, zdd, kc);
        let k2 = f(&add(&s, &k1, dt / 2.0), zdd, kc);
        let k3 = f(&add(&s, &k2, dt / 2.0), zdd, kc);
        let k4 = f(&add(&s, &k3, dt), zdd, kc);
        for i in 0..5 {
            s[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
    }
    s
}

fn bench(c: &mut Criterion) {
    let file =
        SourceFile::load(std::path::Path::new("patches/fig13.patch")).expect("patches/fig13.patch");
    let compiled = compile(&file).expect("fig13 compiles");
    let settings = Settings {
        pots: vec![("Q15".into(), 0.231)],
        time: Some(10.0),
        dt: Some(1e-4),
        ..Default::default()
    };
    let mut g = c.benchmark_group("fig13_10s_dt1e-4");
    g.sample_size(20);
    g.bench_function("emulator", |b| {
        b.iter(|| {
            let mut c = compiled.clone();
            black_box(run_into(&mut c, &settings, &mut Discard).unwrap().steps)
        })
    });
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
    g.bench_function("hand_written_rk4", |b| {
        b.iter(|| black_box(hand_written(black_box(23.1), 1e-4, 100_000)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
