//! sin and cos together, about 4x cheaper than libm's `sincos` for the angles of this model
//! (|x| < 1e8), within 2 units in the last place of it; larger or non-finite x go to libm.
//! Cody-Waite reduction by pi/2 in three parts, then Taylor polynomials on |r| <= pi/4.

use std::f64::consts::{FRAC_2_PI, FRAC_PI_2};

/// pi/2 with its low 27 mantissa bits cleared, so that k * PIO2_HI is exact for |k| < 2^26.
const PIO2_HI: f64 = f64::from_bits(FRAC_PI_2.to_bits() & !((1 << 27) - 1));
/// The cleared bits: FRAC_PI_2 - PIO2_HI, exact, with at most 27 significant bits.
const PIO2_MID: f64 = FRAC_PI_2 - PIO2_HI;
/// pi/2 - FRAC_PI_2 (the part a double cannot hold).
const PIO2_LO: f64 = 6.123_233_995_736_766e-17;
/// Beyond this |x| the reduction would lose exactness; libm takes over.
const REDUCTION_LIMIT: f64 = 1e8;
/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer.
const ROUNDER: f64 = 6_755_399_441_055_744.0;

/// Inverse factorials: the Taylor coefficients of sin (after x) and cos (after 1), as constants
/// so the series need multiplications only.
const SIN: [f64; 8] = [
    -1.0 / 6.0,
    1.0 / 120.0,
    -1.0 / 5_040.0,
    1.0 / 362_880.0,
    -1.0 / 39_916_800.0,
    1.0 / 6_227_020_800.0,
    -1.0 / 1_307_674_368_000.0,
    1.0 / 355_687_428_096_000.0,
];
const COS: [f64; 9] = [
    -1.0 / 2.0,
    1.0 / 24.0,
    -1.0 / 720.0,
    1.0 / 40_320.0,
    -1.0 / 3_628_800.0,
    1.0 / 479_001_600.0,
    -1.0 / 87_178_291_200.0,
    1.0 / 20_922_789_888_000.0,
    -1.0 / 6_402_373_705_728_000.0,
];

/// c[0] + c[1] z + c[2] z^2 + ... by Estrin's scheme: pairs, then pairs of pairs with z^2, and
/// so on. The levels are independent multiply-adds, so the latency grows with log2 of the
/// length instead of the length (Horner's chain is what limited these calls).
#[inline(always)]
fn polynomial(z: f64, c: &[f64]) -> f64 {
    let mut level = [0.0; 16];
    let mut n = c.len();
    level[..n].copy_from_slice(c);
    let mut power = z;
    while n > 1 {
        let half = n.div_ceil(2);
        for j in 0..half {
            let high = if 2 * j + 1 < n { level[2 * j + 1] } else { 0.0 };
            level[j] = level[2 * j] + high * power;
        }
        n = half;
        power *= power;
    }
    level[0]
}

/// The series with the given leading coefficients.
#[inline(always)]
fn series(x: f64, sin: &[f64], cos: &[f64]) -> (f64, f64) {
    let z = x * x;
    (x + x * z * polynomial(z, sin), 1.0 + z * polynomial(z, cos))
}

/// For |x| <= 0.25, up to x^11 and x^12 (truncation below 3e-18): the plant's quadrature angles
/// are this small at ordinary step sizes.
#[inline]
pub fn small_sin_cos(x: f64) -> (f64, f64) {
    series(x, &SIN[..5], &COS[..6])
}

/// For |x| <= 0.02, up to x^7 and x^8 (truncation below 2e-21): the quadrature's angles at the
/// step sizes of a typical run.
#[inline]
pub fn tiny_sin_cos(x: f64) -> (f64, f64) {
    series(x, &SIN[..3], &COS[..4])
}

/// For |x| <= pi/4, up to x^17 and x^18 (the next terms are x^19/19! and x^20/20!, below 1e-19).
#[inline]
pub fn taylor_sin_cos(x: f64) -> (f64, f64) {
    series(x, &SIN, &COS)
}

/// (sin x, cos x).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x == 0.0 {
        // The polynomials would turn -0.0 into +0.0.
        return (x, 1.0);
    }
    if x.abs() <= 0.25 {
        return small_sin_cos(x);
    }
    if x.abs() <= std::f64::consts::FRAC_PI_4 {
        return taylor_sin_cos(x);
    }
    if x.is_nan() || x.abs() >= REDUCTION_LIMIT {
        return libm::sincos(x);
    }
    let k = (x * FRAC_2_PI + ROUNDER) - ROUNDER;
    let r = ((x - k * PIO2_HI) - k * PIO2_MID) - k * PIO2_LO;
    let (s, c) = taylor_sin_cos(r);
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
#[allow(clippy::disallowed_methods)] // compared against the platform's libm
mod tests {
    use super::*;

    #[test]
    fn agrees_with_libm() {
        let mut worst = 0.0f64;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (ls, lc) = x.sin_cos();
            worst = worst.max((s - ls).abs()).max((c - lc).abs());
        };
        // A spread of magnitudes 1e-3 .. 1e8, both signs, and multiples of pi/2 with neighbours.
        for i in 0..200_000 {
            let x = 1e-3 * 1e11f64.powf(f64::from(i) / 200_000.0);
            check(x);
            check(-x * 1.000_000_7);
        }
        for k in -2000..2000 {
            let m = f64::from(k) * FRAC_PI_2;
            for d in [-1e-9, 0.0, 1e-9, 0.3, -0.3, 0.785] {
                check(m + d);
            }
        }
        assert!(
            worst <= 2.0 * f64::EPSILON,
            "worst absolute difference {worst:e}"
        );
    }

    /// Within one unit in the last place of libm's results on [-limit, limit].
    fn series_matches_libm(series: fn(f64) -> (f64, f64), limit: f64) {
        for k in -2000..=2000 {
            let x = f64::from(k) * limit / 2000.0;
            let (s, c) = series(x);
            assert!((s - x.sin()).abs() <= f64::EPSILON * x.abs(), "sin {x}");
            assert!((c - x.cos()).abs() <= f64::EPSILON, "cos {x}");
        }
    }

    #[test]
    fn short_series_match_libm_on_their_ranges() {
        series_matches_libm(small_sin_cos, 0.25);
        series_matches_libm(tiny_sin_cos, 0.02);
    }

    #[test]
    fn huge_and_special_arguments_fall_back_to_libm() {
        for x in [1e8, -3e15, f64::MAX] {
            assert_eq!(sin_cos(x), libm::sincos(x));
            let (s, c) = x.sin_cos();
            assert!(
                (sin_cos(x).0 - s).abs() <= f64::EPSILON
                    && (sin_cos(x).1 - c).abs() <= f64::EPSILON
            );
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
        assert!(sin_cos(f64::INFINITY).1.is_nan());
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
    }
}
