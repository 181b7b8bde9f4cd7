//! The analyses on the thesis patches against the closed forms of RECONSTRUCTION.md.

use crate::reference;

use analog::analysis::linear::linearise;
use analog::analysis::sweep::{self, Plan};
use analog::analysis::Arg;
use analog::compiler::{compile, Compiled};
use analog::setup::{PotRange, Pots, Request, Setup};
use analog::source::SourceFile;
use std::f64::consts::PI;

const F_M: f64 = 30.0 / (2.0 * PI);

/// The patch's own timing, or the step `dt`, for a sweep of the patch as it is set.
fn setup(c: &Compiled, dt: Option<f64>) -> Setup {
    let request = Request {
        dt,
        ..Request::default()
    };
    Setup::stepping(c, &request, PotRange::Machine).unwrap()
}

fn patch(name: &str, q15: f64) -> Compiled {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("patches")
        .join(name);
    let mut c = compile(&SourceFile::load(&path).unwrap()).unwrap();
    let request = Request {
        pots: vec![("Q15".into(), q15)],
        ..Request::default()
    };
    Pots::new(&c, &request, PotRange::Machine)
        .unwrap()
        .apply(&mut c)
        .unwrap();
    c
}

#[test]
fn linear_model_of_fig12_and_mode1_is_the_closed_form_transmissibility() {
    for (name, q15s, mode1) in [
        ("fig12.patch", [0.0, 0.0231, 0.231], false),
        ("mode1.patch", [0.0, 0.0231, 0.5], true),
    ] {
        for q15 in q15s {
            let c = patch(name, q15);
            let m = linearise(&c).unwrap();
            let (i, o) = (
                m.output_index("zdot_in_s", Arg::Input).unwrap(),
                m.output_index("xdot_in_s", Arg::Output).unwrap(),
            );
            for k in 0..40 {
                let f = F_M * 0.2 * 20f64.powf(k as f64 / 39.0);
                let w = 2.0 * PI * f;
                let exact = if mode1 {
                    reference::transmissibility_mode1(w, reference::kc_mode1(q15))
                } else {
                    reference::transmissibility_mode2(w, reference::kc_mode2(q15))
                };
                let got = m.transfer(o, i, 0, f);
                assert!(
                    (got - exact).norm() <= 1e-6 * exact.norm(),
                    "{name} Q15={q15} f={f}: {got} vs {exact}"
                );
            }
        }
    }
}

#[test]
fn fig17_natural_frequencies_at_control_off() {
    // Equal stages, K/M = 900: ω² = 900·(3 ∓ √5)/2, i.e. ω = 30·(√5 ∓ 1)/2 rad/s.
    let m = linearise(&patch("fig17.patch", 0.0)).unwrap();
    let ev = m.eigenvalues().unwrap();
    for want in [
        30.0 * (5f64.sqrt() - 1.0) / 2.0,
        30.0 * (5f64.sqrt() + 1.0) / 2.0,
    ] {
        let f = want / (2.0 * PI);
        assert!(
            ev.iter()
                .any(|e| e.im > 0.0 && (e.freq_hz - f).abs() < 1e-4),
            "no mode at {f} Hz in {ev:?}"
        );
    }
    assert!((30.0 * (5f64.sqrt() - 1.0) / 2.0 / (2.0 * PI) - 2.9509).abs() < 1e-4);
    assert!((30.0 * (5f64.sqrt() + 1.0) / 2.0 / (2.0 * PI) - 7.7255).abs() < 1e-4);
}

#[test]
fn fig17_sweep_of_both_masses_matches_the_linear_model() {
    for (q15, freqs) in [
        (0.231, &[1.0, 2.95, 5.0, 7.73, 12.0][..]),
        (0.0, &[5.0][..]),
    ] {
        let c = patch("fig17.patch", q15);
        let m = linearise(&c).unwrap();
        let src = m.input_index(Some("F01")).unwrap();
        for out in ["x1dd_g", "x2dd_g"] {
            let plan = Plan::new(&c, &setup(&c, None), "zdd_g", out, Some("F01")).unwrap();
            plan.check(freqs).unwrap();
            let points = sweep::sweep(&plan, freqs, &|| {}).unwrap();
            let (i, o) = (
                m.output_index("zdd_g", Arg::Input).unwrap(),
                m.output_index(out, Arg::Output).unwrap(),
            );
            for p in points {
                let exact = m.transfer(o, i, src, p.freq_hz);
                assert!(p.settled, "{out} at {} Hz did not settle", p.freq_hz);
                assert!(
                    (p.ratio - exact).norm() <= 0.01 * exact.norm(),
                    "Q15={q15} {out} {} Hz: swept {} vs exact {exact}",
                    p.freq_hz,
                    p.ratio
                );
            }
        }
    }
}
