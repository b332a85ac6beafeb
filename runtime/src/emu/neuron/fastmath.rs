//! Table-driven `exp` and `ln` for the exact soma solver (`NeuronState::step_exact`).
//!
//! Each Newton iteration of the exact solver costs one `exp` and one `ln`, and its level tests
//! two more `ln`s; through glibc (PLT call, errno wrapper, special-case tests) each is ≈ 50
//! instructions. These are the same textbook reductions inline, for finite arguments in the
//! normal range (anything else goes to `std`):
//! * `exp(x)`: `x = k ln2/64 + f`, `|f| ≤ ln2/128`, `e^x = 2^{k/64} e^f` with `2^{j/64}` from
//!   a 64-entry table, the exponent added to its bits, and `e^f − 1` by its Taylor polynomial
//!   of degree 5 (truncation `f⁶/720 ≤ 3.5e-17`); the reduction uses fdlibm's two-part ln2
//!   (the high part has 32 bits, so `k ln2_hi` is exact);
//! * `ln(x)`: `x = 2^k z` with `z ∈ [0.6875, 1.375)`, `z` in one of 128 sub-intervals of
//!   centre `c` (width ≤ 2^-7), `ln x = k ln2 + ln c + ln(1 + r)`, `r = z/c − 1`
//!   (`|r| ≤ 2^-8`, one rounding: `z · (1/c) − 1`), `ln(1 + r)` by its series to `r⁶`
//!   (truncation `|r|⁷/7 < 2e-18`).
//!
//! Errors (tested against `std` below): `exp` within 4 ulp relative; `ln` within
//! `3e-16 + 2^-51 |ln x|` absolute (the rounding of `r` is ≈ 1.1e-16 absolute, so close to
//! `x = 1` the error is absolute rather than relative, which is what the solver needs: its
//! residual and its times are sums of logarithms of order one). They are not correctly
//! rounded, so results differ from `std`'s at the rounding level.

use std::sync::OnceLock;

/// log2 of the `exp` table size.
const EXP_BITS: u32 = 6;
/// log2 of the `ln` table size.
const LN_BITS: u32 = 7;
/// fdlibm's `ln 2` in two parts: 32 significant bits, and the rest.
const LN2_HI: f64 = f64::from_bits(0x3fe6_2e42_fee0_0000);
const LN2_LO: f64 = f64::from_bits(0x3dea_39ef_3579_3c76);
/// `1.5 · 2^52`: adding it rounds to an integer held in the low mantissa bits.
const SHIFT: f64 = 6_755_399_441_055_744.0;
/// Bits of 0.6875: `ln` reduces `x` to `[0.6875, 1.375)`, so no sub-interval straddles 1.
const LN_OFF: u64 = 0x3fe6_0000_0000_0000;

/// The tables: `2^{j/64}`, and per `ln` sub-interval `(1/c, ln c)`.
pub(super) struct Tables {
    exp2: [f64; 1 << EXP_BITS],
    ln: [(f64, f64); 1 << LN_BITS],
}

/// The tables, built once (with `std`'s `exp2` and `ln`, accurate to < 1 ulp).
#[inline]
pub(super) fn tables() -> &'static Tables {
    static T: OnceLock<Tables> = OnceLock::new();
    T.get_or_init(|| {
        let mut exp2 = [0.0; 1 << EXP_BITS];
        for (j, e) in exp2.iter_mut().enumerate() {
            *e = (j as f64 / (1 << EXP_BITS) as f64).exp2();
        }
        let mut ln = [(0.0, 0.0); 1 << LN_BITS];
        for (i, l) in ln.iter_mut().enumerate() {
            let step = 1u64 << (52 - LN_BITS);
            let a = f64::from_bits(LN_OFF + i as u64 * step);
            let b = f64::from_bits(LN_OFF + (i as u64 + 1) * step);
            let inv_c = 2.0 / (a + b);
            // ln c of the rounded 1/c, so that z·(1/c) − 1 is the exact remainder.
            *l = (inv_c, -inv_c.ln());
        }
        Tables { exp2, ln }
    })
}

/// `std`'s `exp`, the rare fallback of [`Tables::exp`]: out of line and cold, so that the
/// compiler cannot speculate the call into the hot path (`exp` is a pure intrinsic; see
/// `soma::logistic_exact`). The same value as `x.exp()`.
#[cold]
#[inline(never)]
fn std_exp(x: f64) -> f64 {
    x.exp()
}

/// `std`'s `ln`, the rare fallback of [`Tables::ln`] (out of line and cold, as [`std_exp`]).
#[cold]
#[inline(never)]
fn std_ln(x: f64) -> f64 {
    x.ln()
}

impl Tables {
    /// `e^x` (see the module doc; `std` outside `|x| ≤ 700` and for NaN).
    #[inline]
    pub(super) fn exp(&self, x: f64) -> f64 {
        // |x| > 700 or NaN, on the bits (a NaN's are above those of every finite number).
        if x.to_bits() & !(1 << 63) > 700f64.to_bits() {
            return std_exp(x);
        }
        let n = (1 << EXP_BITS) as f64;
        let kd = x * (n / std::f64::consts::LN_2) + SHIFT;
        let k = (kd.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
        let kf = kd - SHIFT;
        let f = x - kf * (LN2_HI / n) - kf * (LN2_LO / n);
        let scale = self.exp2[(k & ((1 << EXP_BITS) - 1)) as usize];
        let scale = f64::from_bits((scale.to_bits() as i64 + ((k >> EXP_BITS) << 52)) as u64);
        let p = f + f * f * (1.0 / 2.0 + f * (1.0 / 6.0 + f * (1.0 / 24.0 + f * (1.0 / 120.0))));
        scale + scale * p
    }

    /// `ln x` (see the module doc; `std` for zero, subnormal, negative, infinite and NaN `x`).
    #[inline]
    pub(super) fn ln(&self, x: f64) -> f64 {
        const MIN_NORMAL: u64 = 0x0010_0000_0000_0000;
        const INF: u64 = 0x7ff0_0000_0000_0000;
        let bits = x.to_bits();
        if bits.wrapping_sub(MIN_NORMAL) >= INF - MIN_NORMAL {
            return std_ln(x);
        }
        let tmp = bits.wrapping_sub(LN_OFF);
        let i = ((tmp >> (52 - LN_BITS)) & ((1 << LN_BITS) - 1)) as usize;
        let k = (tmp as i64) >> 52;
        let z = f64::from_bits(bits.wrapping_sub(tmp & (0xfff << 52)));
        let (inv_c, ln_c) = self.ln[i];
        let r = z * inv_c - 1.0;
        let kf = k as f64;
        let p = r
            * r
            * (-1.0 / 2.0
                + r * (1.0 / 3.0 + r * (-1.0 / 4.0 + r * (1.0 / 5.0 + r * (-1.0 / 6.0)))));
        (kf * LN2_HI + ln_c) + (r + (p + kf * LN2_LO))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic spread of arguments: `lo + (hi − lo) u` on a fine grid of `u` plus
    /// golden-ratio jitter.
    fn grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
        (0..n).map(move |i| {
            let u = (i as f64 * 0.618_033_988_749_895).fract();
            lo + (hi - lo) * u
        })
    }

    #[test]
    fn exp_is_within_four_ulp_of_std() {
        let t = tables();
        let ranges = [
            (-1e-6, 1e-6),
            (-0.1, 0.1),
            (-1.0, 1.0),
            (-40.0, 40.0),
            (-700.0, 700.0),
        ];
        for (lo, hi) in ranges {
            for x in grid(lo, hi, 200_000) {
                let (a, b) = (t.exp(x), x.exp());
                assert!(
                    (a - b).abs() <= 4.0 * f64::EPSILON * b,
                    "exp({x}) = {a} vs {b}"
                );
            }
        }
        for x in [0.0, -0.0, 1.0, -1.0, 700.0, -700.0] {
            assert!((t.exp(x) - x.exp()).abs() <= 4.0 * f64::EPSILON * x.exp());
        }
        assert_eq!(t.exp(800.0), f64::INFINITY);
        assert_eq!(t.exp(-800.0), 0.0);
        assert!(t.exp(f64::NAN).is_nan());
    }

    #[test]
    fn ln_is_within_its_absolute_bound_of_std() {
        let t = tables();
        let bound = |l: f64| 3e-16 + 2.0 * f64::EPSILON * l.abs();
        let ranges = [
            (1.0 - 1e-6, 1.0 + 1e-6),
            (0.99, 1.01),
            (0.5, 2.0),
            (1e-3, 1e3),
            (1e-300, 1e-290),
            (1e290, 1e300),
        ];
        for (lo, hi) in ranges {
            for x in grid(lo, hi, 200_000) {
                let (a, b) = (t.ln(x), x.ln());
                assert!((a - b).abs() <= bound(b), "ln({x}) = {a} vs {b}");
            }
        }
        // Every sub-interval, both binades of each, and the edges of the reduction.
        for i in 0..(1u64 << 20) {
            let x = f64::from_bits(0x3fd0_0000_0000_0000 + i * (1 << 34) + (i * 7919) % (1 << 34));
            let (a, b) = (t.ln(x), x.ln());
            assert!((a - b).abs() <= bound(b), "ln({x}) = {a} vs {b}");
        }
        for x in [1.0, 0.6875, 1.375, 2.0, 0.5, f64::MIN_POSITIVE, f64::MAX] {
            assert!((t.ln(x) - x.ln()).abs() <= bound(x.ln()), "ln({x})");
        }
        assert!(t.ln(1.0).abs() <= 3e-16);
        assert_eq!(t.ln(0.0), f64::NEG_INFINITY);
        assert!(t.ln(-1.0).is_nan() && t.ln(f64::NAN).is_nan());
        assert_eq!(t.ln(f64::INFINITY), f64::INFINITY);
        assert!((t.ln(1e-310) - 1e-310f64.ln()).abs() < 1e-13);
    }
}
