//! The example library (`patches/examples/`) against answers computed another way: closed
//! forms (the sine–cosine generator, the pendulum's elliptic-integral period, the bouncing
//! balls' apexes and impact times, the spring floor's and the ideal instantaneous bounce's),
//! published constants (the van der Pol limit cycle) and an
//! independent RK4 integration of the physical equations written here (van der Pol, Lorenz).
//!
//! Run with `cargo test --test it examples:: -- --nocapture` to see the measured errors.

use crate::common::run;
use analog::compiler::{compile, Compiled};
use analog::setup::Request;
use analog::solver::Outcome;
use analog::source::SourceFile;
use analog::trace::Trace;
use std::f64::consts::PI;
use std::path::PathBuf;

fn text(name: &str) -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("patches/examples")
        .join(name);
    SourceFile::load(&path)
        .unwrap_or_else(|e| panic!("{name}: {e}"))
        .text
}

fn build(name: &str, text: &str) -> Compiled {
    compile(&SourceFile::new(name, text)).unwrap_or_else(|e| panic!("{name} does not compile: {e}"))
}

/// Runs a patch with its own settings (or `time`), checks it completed with no overload.
fn trace(name: &str, text: &str, time: Option<f64>) -> Trace {
    let mut c = build(name, text);
    let settings = Request {
        time,
        ..Request::default()
    };
    let r = run(&mut c, &settings).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(r.report.outcome, Outcome::Completed, "{name}");
    for (id, a) in c.amplifiers.iter().zip(&r.report.amps) {
        assert!(
            !a.overloaded(),
            "{name}: {id} overloads (peak {:.2} V at {} s)",
            a.peak,
            a.peak_time
        );
    }
    r.trace
}

fn column<'a>(t: &'a Trace, name: &str) -> &'a [f64] {
    t.column(name)
        .unwrap_or_else(|| panic!("no channel `{name}`"))
}

/// Times where `y` crosses zero upward, by linear interpolation between samples.
fn up_crossings(t: &[f64], y: &[f64]) -> Vec<f64> {
    (1..y.len())
        .filter(|&i| y[i - 1] < 0.0 && y[i] >= 0.0)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * (-y[i - 1] / (y[i] - y[i - 1])))
        .collect()
}

/// Local maxima of `y` (time, value), refined by the parabola through the three samples.
fn maxima(t: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    (1..y.len() - 1)
        .filter(|&i| y[i] > y[i - 1] && y[i] >= y[i + 1])
        .map(|i| {
            let (a, b, c) = (y[i - 1], y[i], y[i + 1]);
            let h = t[i + 1] - t[i];
            let d = a - 2.0 * b + c;
            let s = if d == 0.0 { 0.0 } else { 0.5 * (a - c) / d };
            (t[i] + s * h, b - 0.25 * (a - c) * s)
        })
        .collect()
}

/// Classic RK4 of `f` from `y0` with step `h`, sampled every `every` steps.
fn rk4<const N: usize>(
    f: impl Fn(&[f64; N]) -> [f64; N],
    y0: [f64; N],
    h: f64,
    steps: usize,
    every: usize,
) -> Vec<[f64; N]> {
    let add = |y: &[f64; N], k: &[f64; N], c: f64| std::array::from_fn(|i| y[i] + c * k[i]);
    let mut y = y0;
    let mut out = vec![y];
    for s in 1..=steps {
        let k1 = f(&y);
        let k2 = f(&add(&y, &k1, h / 2.0));
        let k3 = f(&add(&y, &k2, h / 2.0));
        let k4 = f(&add(&y, &k3, h));
        y = std::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]));
        if s % every == 0 {
            out.push(y);
        }
    }
    out
}

#[test]
fn oscillator_holds_its_amplitude_over_100_periods() {
    let tr = trace("oscillator", &text("oscillator.patch"), Some(100.0));
    let (t, x) = (&tr.time, column(&tr, "x"));
    // The realised ω: pot 0.6283 into gain 10.
    let w = 10.0 * 0.6283;
    let worst = t
        .iter()
        .zip(x)
        .map(|(&t, &x)| (x - (w * t).cos()).abs())
        .fold(0.0, f64::max);
    let peaks = maxima(t, x);
    assert!(peaks.len() >= 99, "{} peaks", peaks.len());
    let last = peaks.last().unwrap().1;
    println!("oscillator: worst |x − cos ωt| over 100 s = {worst:.2e}, last peak {last:.9}");
    assert!(worst < 1e-6, "x drifts from cos ωt by {worst:e}");
    assert!(
        (last - 1.0).abs() < 1e-6,
        "amplitude after 100 periods {last}"
    );
}

#[test]
fn van_der_pol_limit_cycle_has_the_published_amplitude_and_period() {
    let tr = trace("vanderpol", &text("vanderpol.patch"), None);
    let (t, x) = (&tr.time, column(&tr, "x"));
    // Published μ = 1 values: amplitude 2.00862, period 6.66329.
    let settled: Vec<(f64, f64)> = maxima(t, x).into_iter().filter(|p| p.0 > 20.0).collect();
    let ups: Vec<f64> = up_crossings(t, x)
        .into_iter()
        .filter(|&c| c > 20.0)
        .collect();
    let amp = settled.iter().map(|p| p.1).fold(0.0, f64::max);
    let periods: Vec<f64> = ups.windows(2).map(|w| w[1] - w[0]).collect();
    let period = periods.iter().sum::<f64>() / periods.len() as f64;
    println!("van der Pol: amplitude {amp:.6}, period {period:.6}");
    assert!((amp - 2.00862).abs() < 2e-4, "amplitude {amp}");
    assert!((period - 6.66329).abs() < 2e-4, "period {period}");

    // And the whole trace against an independent integration of x'' = (1 − x²)x' − x.
    let reference = rk4(
        |y: &[f64; 2]| [y[1], (1.0 - y[0] * y[0]) * y[1] - y[0]],
        [2.0, 0.0],
        1e-4,
        400_000,
        10,
    );
    let v = column(&tr, "v");
    let worst = (0..x.len())
        .map(|i| {
            (x[i] - reference[i][0])
                .abs()
                .max((v[i] - reference[i][1]).abs())
        })
        .fold(0.0, f64::max);
    println!("van der Pol: worst deviation from the reference over 40 s = {worst:.2e}");
    assert!(worst < 1e-6, "{worst:e}");
}

#[test]
fn lorenz_follows_an_independent_integration() {
    let tr = trace("lorenz", &text("lorenz.patch"), Some(15.0));
    // The patch's β is the four-digit pot setting: 10 × 0.2667.
    let (s, r, b) = (10.0, 28.0, 2.667);
    let reference = rk4(
        |y: &[f64; 3]| {
            [
                s * (y[1] - y[0]),
                y[0] * (r - y[2]) - y[1],
                y[0] * y[1] - b * y[2],
            ]
        },
        [1.0, 1.0, 1.0],
        1e-5,
        1_500_000,
        100,
    );
    let cols = [column(&tr, "x"), column(&tr, "y"), column(&tr, "z")];
    assert_eq!(cols[0].len(), reference.len());
    // Chaos multiplies any difference by about e^(0.9 t): compare the first 15 s.
    let worst = (0..reference.len())
        .flat_map(|i| (0..3).map(move |k| (i, k)))
        .map(|(i, k)| (cols[k][i] - reference[i][k]).abs())
        .fold(0.0, f64::max);
    let zmax = cols[2].iter().copied().fold(0.0, f64::max);
    println!("Lorenz: worst deviation over 15 s = {worst:.2e}, z peak {zmax:.3}");
    assert!(worst < 1e-3, "{worst:e}");
    assert!(zmax > 40.0 && zmax < 49.0, "z peak {zmax}");
}

/// K(k), the complete elliptic integral of the first kind, by the arithmetic–geometric mean.
fn elliptic_k(k: f64) -> f64 {
    let (mut a, mut g) = (1.0, (1.0 - k * k).sqrt());
    while (a - g).abs() > 1e-15 {
        (a, g) = (0.5 * (a + g), (a * g).sqrt());
    }
    PI / (2.0 * a)
}

#[test]
fn pendulum_period_grows_with_amplitude_as_the_elliptic_integral_says() {
    let base = text("pendulum.patch");
    let w0 = (4.0 * PI).sqrt();
    for theta0 in [10.0_f64, 45.0, 90.0, 135.0, 170.0] {
        let ic = theta0 / 1.8;
        let patch = base.replacen("ic=50 <- Q01*10", &format!("ic={ic} <- Q01*10"), 1);
        let tr = trace("pendulum", &patch, None);
        let (t, th) = (&tr.time, column(&tr, "theta_deg"));
        let ups = up_crossings(t, th);
        let period = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
        let want = 4.0 / w0 * elliptic_k((theta0.to_radians() / 2.0).sin());
        let amp = maxima(t, th).iter().map(|p| p.1).fold(0.0, f64::max);
        println!(
            "pendulum θ₀ = {theta0}°: period {period:.6} s, elliptic {want:.6} s, peak {amp:.5}°"
        );
        assert!(
            (period - want).abs() < 1e-5 * want,
            "θ₀ = {theta0}: {period} vs {want}"
        );
        assert!(
            (amp - theta0).abs() < 1e-4 * theta0,
            "θ₀ = {theta0}: peak {amp}"
        );
    }
}

#[test]
fn bouncing_ball_apexes_fall_by_e_squared_and_impacts_come_on_time() {
    let tr = trace("bouncing_ball", &text("bouncing_ball.patch"), None);
    let (t, h) = (&tr.time, column(&tr, "height_m"));
    // The contact as the pots realise it: ω² = 3600, 2ζω = 8.502.
    let (g, w) = (9.81_f64, 60.0_f64);
    let zeta = 8.502 / (2.0 * w);
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let e = (-zeta * PI / (1.0 - zeta * zeta).sqrt()).exp();
    let contact = PI / wd;
    // Closed form: impact n at speed v_n = eⁿ·v₁, apex n at e²ⁿ m.
    let v1 = (2.0 * g).sqrt();
    let mut impacts = vec![(2.0 / g).sqrt()];
    let mut apexes = Vec::new();
    let mut v = v1;
    for _ in 0..6 {
        let exit = impacts.last().unwrap() + contact;
        v *= e;
        apexes.push((exit + v / g, v * v / (2.0 * g)));
        impacts.push(exit + 2.0 * v / g);
    }
    let flights: Vec<(f64, f64)> = maxima(t, h).into_iter().filter(|p| p.1 > 0.01).collect();
    for (n, (&(tw, hw), &(tg, hg))) in apexes.iter().zip(&flights[..]).enumerate() {
        println!(
            "bounce {}: apex {hg:.6} m at {tg:.5} s, closed form {hw:.6} m at {tw:.5} s",
            n + 1
        );
        assert!((hg - hw).abs() < 1e-5, "apex {}: {hg} vs {hw}", n + 1);
        assert!((tg - tw).abs() < 1e-5, "apex {} time: {tg} vs {tw}", n + 1);
    }
    assert!(flights.len() >= apexes.len());
    // Impacts: the height falls through zero.
    let downs: Vec<f64> = (1..h.len())
        .filter(|&i| h[i - 1] > 0.0 && h[i] <= 0.0)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * (h[i - 1] / (h[i - 1] - h[i])))
        .collect();
    for (n, (&got, &want)) in downs.iter().zip(&impacts).enumerate() {
        assert!(
            (got - want).abs() < 1e-5,
            "impact {}: {got} vs {want}",
            n + 1
        );
    }
    // e itself: the ratio of successive apexes is e² = 0.64.
    assert!((e - 0.8).abs() < 1e-5, "e = {e}");
    let ratio = flights[1].1 / flights[0].1;
    assert!((ratio - 0.64).abs() < 1e-4, "apex ratio {ratio}");
}

#[test]
fn ideal_bouncing_ball_reverses_at_the_impact_instant() {
    let tr = trace(
        "bouncing_ball_ideal",
        &text("bouncing_ball_ideal.patch"),
        None,
    );
    let (t, h, v) = (&tr.time, column(&tr, "height_m"), column(&tr, "v_mps"));
    // Closed form of an ideal ball: impact k + 1 at t_k + 2eᵏv₁/g, apex k at t_k + eᵏv₁/g,
    // e²ᵏ m high.
    let (g, e) = (9.81_f64, 0.8_f64);
    let v1 = (2.0 * g).sqrt();
    let mut impacts = vec![(2.0 / g).sqrt()];
    let mut apexes = Vec::new();
    for k in 1..=8 {
        let (tk, vk) = (impacts[k - 1], e.powi(k as i32) * v1);
        apexes.push((tk + vk / g, vk * vk / (2.0 * g)));
        impacts.push(tk + 2.0 * vk / g);
    }
    // Every apex of the 3.4 s run: the flights are parabolas, so the refined maxima are exact.
    let flights = maxima(t, h);
    assert_eq!(flights.len(), 8, "apexes {flights:?}");
    for (k, (&(tw, hw), &(tg, hg))) in apexes.iter().zip(&flights).enumerate() {
        println!(
            "bounce {}: apex {hg:.9} m at {tg:.7} s, closed form {hw:.9} m at {tw:.7} s",
            k + 1
        );
        assert!((hg - hw).abs() < 1e-10, "apex {}: {hg} vs {hw}", k + 1);
        assert!((tg - tw).abs() < 1e-10, "apex {} time: {tg} vs {tw}", k + 1);
    }
    // Impacts, from the two samples around each velocity reversal: before it v = v_a − g(t − t_a)
    // reaches v⁻ at the impact τ, after it v = −e·v⁻ − g(t − τ); two samples fix τ.
    let located: Vec<f64> = (1..v.len())
        .filter(|&i| v[i - 1] < 0.0 && v[i] > 0.0)
        .map(|i| (v[i] + e * v[i - 1] + e * g * t[i - 1] + g * t[i]) / (g * (1.0 + e)))
        .collect();
    assert_eq!(located.len(), 8, "impacts {located:?}");
    for (k, (&got, &want)) in located.iter().zip(&impacts).enumerate() {
        println!("impact {}: {got:.9} s, closed form {want:.9} s", k + 1);
        assert!(
            (got - want).abs() < 1e-10,
            "impact {}: {got} vs {want}",
            k + 1
        );
    }
    // The ball never sinks into the floor by more than the sampling shows of a rising ball.
    assert!(h.iter().all(|&x| x > -1e-9), "below the floor");
}

#[test]
fn oscilloscope_repeats_the_closed_form_step_response_every_repetition() {
    let tr = trace("oscilloscope", &text("oscilloscope.patch"), None);
    let (wn, z) = (20.0_f64, 0.2_f64);
    let wd = wn * (1.0 - z * z).sqrt();
    let step = |t: f64| {
        1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
    };
    let x = column(&tr, "x");
    assert_eq!(tr.rep.len(), x.len(), "a rep-op trace numbers every row");
    let mut seen = vec![0usize; 9];
    let mut worst = 0.0_f64;
    for i in 0..x.len() {
        seen[tr.rep[i] as usize] += 1;
        // Each repetition's time starts at 0 with its OP.
        worst = worst.max((x[i] - step(tr.time[i])).abs());
    }
    println!("oscilloscope: worst |x − closed form| over 8 repetitions = {worst:.2e}");
    assert_eq!(seen[0], 0);
    assert!(
        seen[1..].iter().all(|&n| n == seen[1] && n >= 1500),
        "{seen:?}"
    );
    assert!(worst < 1e-6, "{worst:e}");
}
