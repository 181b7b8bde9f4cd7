//! fig13's physical equations (RECONSTRUCTION.md) integrated by hand-written RK4, the
//! baselines of `benches/fig13.rs` and `examples/fig13_hand_folded.rs` (for callgrind).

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
pub fn hand_written(kc: f64, dt: f64, steps: usize) -> [f64; 5] {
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

/// The folded hand-written RK4: the same ODE with its constants multiplied out once.
pub fn hand_folded(kc: f64, dt: f64, steps: usize) -> [f64; 5] {
    // ẍ = a·w + b·ẇ;  ÿ = p·(C_a ẍ − v) + q·y + r·ẏ;  v̇ = C_a ẍ − v  (τ = 1).
    let (a, b) = (-WM2, -CM);
    let inv = 1.0 / (TAU_A * TAU_B);
    let p = -kc / C_F * inv;
    let q = -inv;
    let r = -(TAU_A + TAU_B) * inv;
    let itau = 1.0 / TAU;
    let (h2, h6) = (0.5 * dt, dt / 6.0);
    let f = |w: f64, wd: f64, y: f64, yd: f64, v: f64, zdd: f64| {
        let xdd = a * w + b * wd;
        let e = C_A * xdd - v;
        let ydd = p * e + q * y + r * yd;
        (wd, xdd - zdd - ydd, yd, ydd, e * itau)
    };
    let (mut w, mut wd, mut y, mut yd, mut v) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for n in 0..steps {
        let zdd = if n >= 1000 { G } else { 0.0 };
        let k1 = f(w, wd, y, yd, v, zdd);
        let k2 = f(
            w + h2 * k1.0,
            wd + h2 * k1.1,
            y + h2 * k1.2,
            yd + h2 * k1.3,
            v + h2 * k1.4,
            zdd,
        );
        let k3 = f(
            w + h2 * k2.0,
            wd + h2 * k2.1,
            y + h2 * k2.2,
            yd + h2 * k2.3,
            v + h2 * k2.4,
            zdd,
        );
        let k4 = f(
            w + dt * k3.0,
            wd + dt * k3.1,
            y + dt * k3.2,
            yd + dt * k3.3,
            v + dt * k3.4,
            zdd,
        );
        w += h6 * (k1.0 + 2.0 * (k2.0 + k3.0) + k4.0);
        wd += h6 * (k1.1 + 2.0 * (k2.1 + k3.1) + k4.1);
        y += h6 * (k1.2 + 2.0 * (k2.2 + k3.2) + k4.2);
        yd += h6 * (k1.3 + 2.0 * (k2.3 + k3.3) + k4.3);
        v += h6 * (k1.4 + 2.0 * (k2.4 + k3.4) + k4.4);
    }
    [w, wd, y, yd, v]
}
