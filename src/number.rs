//! Numbers as text: `g`, %g-style, so that `--time 1e300` is not echoed as 301 digits
//! and 0.009000000000000001 reads 0.009; `format_time` for times on the output grid.

/// Significant digits a message shows: enough for any setting a user types, few enough to
/// hide binary rounding (0.1 + 0.2 → 0.3).
const DIGITS: i32 = 9;

/// `v` rounded to [`DIGITS`] significant digits in its shortest form: plain decimals from
/// 1e-4 up to 1e9, an exponent beyond (`1e300`, `2.5e-7`); `-0` prints as `0`.
pub fn g(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    if v == 0.0 {
        return "0".into();
    }
    // The exponent after rounding (9.9999999999 rounds up to 1e1).
    let sci = format!("{:.*e}", (DIGITS - 1) as usize, v);
    let (mantissa, exp) = sci.split_once('e').expect("{:e} has an exponent");
    let exp: i32 = exp.parse().expect("an integer exponent");
    if (-4..DIGITS).contains(&exp) {
        let decimals = (DIGITS - 1 - exp).max(0) as usize;
        trim(&format!("{v:.decimals$}")).to_string()
    } else {
        format!("{}e{exp}", trim(mantissa))
    }
}

/// Time printed on the output grid (CSV rows, messages), free of binary noise (0.1 not
/// 0.10000000000000002): rounded to the nanosecond, then Rust's shortest form.
pub fn format_time(t: f64) -> String {
    let rounded = (t * 1e9).round() / 1e9;
    format!("{rounded}")
}

/// Drops trailing zeros of a decimal fraction, and the point if nothing follows it.
fn trim(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::{format_time, g};

    #[test]
    fn times_are_rounded_to_the_nanosecond() {
        for (t, want) in [
            (0.1 + 0.2, "0.3"),
            (3.0 * 0.1, "0.3"),
            (1.0000000004, "1"),
            (1.0000000006, "1.000000001"),
            (2.5, "2.5"),
            (0.0, "0"),
            (-0.25, "-0.25"),
            (1e9, "1000000000"),
        ] {
            assert_eq!(format_time(t), want, "{t:e}");
        }
    }

    #[test]
    fn numbers_read_like_printf_g() {
        for (v, want) in [
            (0.009000000000000001, "0.009"),
            (0.1 + 0.2, "0.3"),
            (1e300, "1e300"),
            (-1e300, "-1e300"),
            (1e-300, "1e-300"),
            (2.5e-7, "2.5e-7"),
            (0.0001, "0.0001"),
            (123456789.0, "123456789"),
            (1234567890.0, "1.23456789e9"),
            (9.9999999999, "10"),
            (4.1779403456, "4.17794035"),
            (-0.0, "0"),
            (5.0, "5"),
            (-0.6667, "-0.6667"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(g(v), want, "{v:e}");
        }
    }
}
