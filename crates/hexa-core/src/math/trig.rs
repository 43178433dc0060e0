//! `sin` and `cos` of one angle together, as the orientation kernels need them on every pose.
//!
//! This is musl's `sincos` (the `libm` crate's port of it, whose bits it reproduces for every
//! input: the tests compare the two on each branch and at each threshold), laid out so that
//! the common case inlines into its caller: an angle below `2^20 π/2` in magnitude is reduced
//! as musl's `__rem_pio2` reduces it (one step for the first four multiples of π/2, two or
//! three Cody–Waite steps otherwise, each product exact) and evaluated by musl's
//! `__sin`/`__cos` kernels, error below 1 ulp; anything larger, and ±∞ and NaN, goes to
//! `libm::sincos` itself. Against glibc's `sincos`, which `f64::sin_cos` calls on Linux, it
//! differs in the last bit now and then (at most 1 ulp, and the tests bound it there) and
//! costs a third as many instructions; and it gives the same bits on every platform with SSE2
//! (or any IEEE double arithmetic without excess precision) and with or without `std`, which
//! the platform's libm does not promise.

// musl's constants as musl writes them, 21 digits that round to the doubles it means.
#![allow(clippy::excessive_precision)]

use crate::math::lanes::Lanes;
use wide::f64x2;

const TOINT: f64 = 1.5 / f64::EPSILON;
/// 2/π (musl's `invpio2`, the same double).
const INV_PIO2: f64 = core::f64::consts::FRAC_2_PI;
/// The first 33 bits of π/2, so that `n · PIO2_1` is exact for `|n| < 2^20`.
const PIO2_1: f64 = 1.570_796_326_734_125_614_17e0;
/// π/2 − PIO2_1.
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;
/// The next 33 bits of π/2.
const PIO2_2: f64 = 6.077_100_506_303_965_976_60e-11;
/// π/2 − (PIO2_1 + PIO2_2).
const PIO2_2T: f64 = 2.022_266_248_795_950_631_54e-21;
/// The next 33 bits of π/2.
const PIO2_3: f64 = 2.022_266_248_711_166_455_80e-21;
/// π/2 − (PIO2_1 + PIO2_2 + PIO2_3).
const PIO2_3T: f64 = 8.478_427_660_368_899_569_97e-32;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// musl's `__sin(x, y, iy)`: sin of `x + y` for `|x| ≤ π/4`, `y` the tail of a reduced angle.
#[inline(always)]
fn k_sin<T: Lanes>(x: T, y: T, has_tail: bool) -> T {
    let c = T::splat;
    let z = x * x;
    let w = z * z;
    let r = c(S2) + z * (c(S3) + z * c(S4)) + z * w * (c(S5) + z * c(S6));
    let v = z * x;
    if has_tail {
        x - ((z * (c(0.5) * y - v * r) - y) - v * c(S1))
    } else {
        x + v * (c(S1) + z * r)
    }
}

/// musl's `__cos(x, y)`: cos of `x + y` for `|x| ≤ π/4`.
#[inline(always)]
fn k_cos<T: Lanes>(x: T, y: T) -> T {
    let c = T::splat;
    let z = x * x;
    let w = z * z;
    let r = z * (c(C1) + z * (c(C2) + z * c(C3))) + w * w * (c(C4) + z * (c(C5) + z * c(C6)));
    let hz = c(0.5) * z;
    let w = c(1.0) - hz;
    w + (((c(1.0) - w) - hz) + (z * r - x * y))
}

/// The high 32 bits of `x` without its sign, as musl compares them.
#[inline(always)]
fn high_word(x: f64) -> u32 {
    ((x.to_bits() >> 32) as u32) & 0x7fff_ffff
}

/// `(sin x, cos x)`, bit for bit `libm::sincos(x)` (see the module's notes).
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let ix = high_word(x);
    if ix <= 0x3fe9_21fb {
        // |x| ≲ π/4; below 2^-27 √2, musl's shortcut.
        if ix < TINY {
            return (x, 1.0);
        }
        return (k_sin(x, 0.0, false), k_cos(x, 0.0));
    }
    // musl's medium case, |x| < 2^20 π/2; above it (and for ±∞, NaN) the full reduction.
    if ix >= LARGE {
        return libm::sincos(x);
    }
    let (n, y0, y1) = reduced(x, ix);
    quadrant(n, k_sin(y0, y1, true), k_cos(y0, y1))
}

/// [`sin_cos`] of `a` and of `b`, the same bits, in the two lanes of one SSE2 register when
/// both take the same kernel (both below π/4, or both reduced: the orientation kernels'
/// first and third angles, near 0 in most poses), one at a time otherwise.
#[inline(always)]
pub fn sin_cos_pair(a: f64, b: f64) -> [(f64, f64); 2] {
    let (ia, ib) = (high_word(a), high_word(b));
    let small = |ix: u32| (TINY..=0x3fe9_21fb).contains(&ix);
    let reducible = |ix: u32| (0x3fe9_21fc..LARGE).contains(&ix);
    if small(ia) && small(ib) {
        let (x, zero) = (f64x2::new([a, b]), f64x2::ZERO);
        let (s, c) = (k_sin(x, zero, false), k_cos(x, zero));
        let ([sa, sb], [ca, cb]) = (s.to_array(), c.to_array());
        return [(sa, ca), (sb, cb)];
    }
    if reducible(ia) && reducible(ib) {
        let ((na, a0, a1), (nb, b0, b1)) = (reduced(a, ia), reduced(b, ib));
        let (y0, y1) = (f64x2::new([a0, b0]), f64x2::new([a1, b1]));
        let (s, c) = (k_sin(y0, y1, true), k_cos(y0, y1));
        let ([sa, sb], [ca, cb]) = (s.to_array(), c.to_array());
        return [quadrant(na, sa, ca), quadrant(nb, sb, cb)];
    }
    [sin_cos(a), sin_cos(b)]
}

/// Below this high word, musl's `sin x = x`, `cos x = 1`.
const TINY: u32 = 0x3e46_a09e;
/// From this high word on (`|x| ≥ 2^20 π/2`, ∞, NaN), `libm::sincos` itself.
const LARGE: u32 = 0x4139_21fb;

/// `x − n π/2` as `(n, head, tail)`, for `π/4 < |x| < 2^20 π/2` (`ix` its high word).
#[inline(always)]
fn reduced(x: f64, ix: u32) -> (i32, f64, f64) {
    small_multiple(x, ix).unwrap_or_else(|| medium(x, ix))
}

/// `(sin, cos)` of `y + n π/2` from those of `y`.
#[inline(always)]
fn quadrant(n: i32, s: f64, c: f64) -> (f64, f64) {
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// musl's `__rem_pio2` below `9π/4`: `x − kπ/2` for the `k` its high word gives (one round,
/// 85 bits), except near `π/2`, `π`, `3π/2` and `2π`, where cancellation needs the medium case.
#[inline(always)]
fn small_multiple(x: f64, ix: u32) -> Option<(i32, f64, f64)> {
    let k = if ix <= 0x400f_6a7a {
        if ix & 0xfffff == 0x921fb {
            return None;
        }
        if ix <= 0x4002_d97c {
            1
        } else {
            2
        }
    } else if ix <= 0x401c_463b {
        if ix <= 0x4015_fdbc {
            if ix == 0x4012_d97c {
                return None;
            }
            3
        } else {
            if ix == 0x4019_21fb {
                return None;
            }
            4
        }
    } else {
        return None;
    };
    let kf = f64::from(k);
    Some(if x.is_sign_positive() {
        let z = x - kf * PIO2_1;
        let y0 = z - kf * PIO2_1T;
        (k, y0, (z - y0) - kf * PIO2_1T)
    } else {
        let z = x + kf * PIO2_1;
        let y0 = z + kf * PIO2_1T;
        (-k, y0, (z - y0) + kf * PIO2_1T)
    })
}

/// musl's `__rem_pio2` medium case (`|x| < 2^20 π/2`): `n = rint(x 2/π)` and `x − n π/2` in two
/// or three Cody–Waite steps, as `(n, head, tail)`.
#[inline(always)]
fn medium(x: f64, ix: u32) -> (i32, f64, f64) {
    let f_n = x * INV_PIO2 + TOINT - TOINT;
    let n = f_n as i32;
    let mut r = x - f_n * PIO2_1;
    let mut w = f_n * PIO2_1T;
    let mut y0 = r - w;
    let ex = (ix >> 20) as i32;
    let ey = ((high_word(y0) >> 20) & 0x7ff) as i32;
    if ex - ey > 16 {
        // Cancellation: a second 33 bits of π/2 (118 bits in all).
        let t = r;
        w = f_n * PIO2_2;
        r = t - w;
        w = f_n * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        let ey = ((high_word(y0) >> 20) & 0x7ff) as i32;
        if ex - ey > 49 {
            // And a third (151 bits), for the angles nearest a multiple of π/2.
            let t = r;
            w = f_n * PIO2_3;
            r = t - w;
            w = f_n * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (n, y0, y1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Uniform};
    use rand_xoshiro::rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn same_bits(x: f64) {
        let (s, c) = sin_cos(x);
        let (ls, lc) = libm::sincos(x);
        assert!(
            s.to_bits() == ls.to_bits() || (s.is_nan() && ls.is_nan()),
            "sin({x:e}) = {s:e}, libm {ls:e}"
        );
        assert!(
            c.to_bits() == lc.to_bits() || (c.is_nan() && lc.is_nan()),
            "cos({x:e}) = {c:e}, libm {lc:e}"
        );
    }

    fn ulps(a: f64, b: f64) -> u64 {
        (a.to_bits() as i64).abs_diff(b.to_bits() as i64)
    }

    #[test]
    fn reproduces_libm_on_every_branch() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(17);
        // Each range exercises one branch: tiny, |x| < π/4, the medium reduction (first,
        // second and third steps), the full reduction above 2^20 π/2.
        for (lo, hi) in [
            (-1e-9, 1e-9),
            (-0.8, 0.8),
            (-10.0, 10.0),
            (-1e3, 1e3),
            (-1.6e6, 1.6e6),
            (-1e9, 1e9),
        ] {
            let d = Uniform::new(lo, hi).unwrap();
            for _ in 0..200_000 {
                same_bits(d.sample(&mut rng));
            }
        }
        // Nearest doubles to multiples of π/2, where the second and third steps are taken.
        for k in -20_000i32..20_000 {
            let x = f64::from(k) * core::f64::consts::FRAC_PI_2;
            for d in -3i64..=3 {
                same_bits(f64::from_bits((x.to_bits() as i64 + d) as u64));
            }
        }
        // Both sides of every high-word threshold of musl's sincos and __rem_pio2, both signs:
        // the branches differ in the reduced argument's last bits, so a wrong branch shows.
        let d = Uniform::new(0u32, u32::MAX).unwrap();
        for hi in [
            0x3e46_a09e_u32,
            0x3fe9_21fb,
            0x3ff9_21fb,
            0x4002_d97c,
            0x4009_21fb,
            0x400f_6a7a,
            0x4012_d97c,
            0x4015_fdbc,
            0x4019_21fb,
            0x401c_463b,
            0x4139_21fb,
        ] {
            for h in [hi - 1, hi, hi + 1] {
                for low in [0, 1, u32::MAX - 1, u32::MAX]
                    .into_iter()
                    .chain((0..2000).map(|_| d.sample(&mut rng)))
                {
                    let x = f64::from_bits((u64::from(h) << 32) | u64::from(low));
                    same_bits(x);
                    same_bits(-x);
                }
            }
        }
        // Just above kπ/4 for k = 3, 5, 7, 9, where the high word still says k − 1 halves of
        // π/2 but rint(x 2/π) says k + 1.
        for k in [3.0, 5.0, 7.0, 9.0] {
            let x0 = k * core::f64::consts::FRAC_PI_4;
            for j in 0..20_000i64 {
                let x = f64::from_bits((x0.to_bits() as i64 + j * 100) as u64);
                same_bits(x);
                same_bits(-x);
            }
        }
        // Within 2^-17 |x| of a multiple of π/2, where the second round is taken or not.
        for k in 1..=8 {
            let x0 = f64::from(k) * core::f64::consts::FRAC_PI_2;
            for j in -400..=400 {
                let x = x0 * (1.0 + f64::from(j) * 2f64.powi(-25));
                same_bits(x);
                same_bits(-x);
            }
        }
        same_bits(3.141_591_678_988_775_4);
        same_bits(2.356_194_619_133_212);
        for x in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            5e-324,
            core::f64::consts::FRAC_PI_4,
            f64::from_bits(0x4139_21fb_0000_0000),
            f64::from_bits(0x4139_21fa_ffff_ffff),
            f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            same_bits(x);
            same_bits(-x);
        }
    }

    /// Angles of every branch of [`sin_cos`] and both sides of its kernels' thresholds.
    fn branch_samples(rng: &mut Xoshiro256PlusPlus) -> Vec<f64> {
        let mut xs = vec![
            0.0,
            1e-10,
            f64::from_bits(u64::from(TINY) << 32),
            f64::from_bits((u64::from(TINY) << 32) - 1),
            0.3,
            core::f64::consts::FRAC_PI_4,
            f64::from_bits(0x3fe9_21fb_ffff_ffff),
            f64::from_bits(0x3fe9_21fc_0000_0000),
            1.4,
            core::f64::consts::FRAC_PI_2,
            2.5,
            core::f64::consts::PI,
            4.0,
            3.0 * core::f64::consts::FRAC_PI_2,
            7.0,
            100.0,
            1e5,
            f64::from_bits(u64::from(LARGE) << 32),
            f64::from_bits((u64::from(LARGE) << 32) - 1),
            1e7,
            f64::MAX,
            f64::INFINITY,
            f64::NAN,
        ];
        let d = Uniform::new(-12.0, 12.0).unwrap();
        xs.extend((0..40).map(|_| d.sample(rng)));
        let negated: Vec<f64> = xs.iter().map(|x| -x).collect();
        xs.extend(negated);
        xs
    }

    #[test]
    fn pairs_are_the_bits_of_one_at_a_time() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(19);
        let xs = branch_samples(&mut rng);
        let same = |(s, c): (f64, f64), (s1, c1): (f64, f64)| {
            (s.to_bits() == s1.to_bits() || (s.is_nan() && s1.is_nan()))
                && (c.to_bits() == c1.to_bits() || (c.is_nan() && c1.is_nan()))
        };
        for &a in &xs {
            for &b in &xs {
                let [pa, pb] = sin_cos_pair(a, b);
                assert!(
                    same(pa, sin_cos(a)) && same(pb, sin_cos(b)),
                    "({a:e}, {b:e})"
                );
            }
        }
        // Many pairs within each shared kernel, where a lane's last bit would differ.
        // Magnitudes with a random sign: below π/4, and reduced (one step, and Cody–Waite).
        let sign = Uniform::new(0u8, 2).unwrap();
        for (lo, hi) in [(1e-8, 0.785), (0.786, 12.0), (12.0, 1e5)] {
            let d = Uniform::new(lo, hi).unwrap();
            let mut draw = || {
                let x: f64 = d.sample(&mut rng);
                if sign.sample(&mut rng) == 0 {
                    x
                } else {
                    -x
                }
            };
            for _ in 0..50_000 {
                let (a, b) = (draw(), draw());
                let [pa, pb] = sin_cos_pair(a, b);
                assert!(
                    same(pa, sin_cos(a)) && same(pb, sin_cos(b)),
                    "({a:e}, {b:e})"
                );
            }
        }
    }

    #[test]
    fn within_one_ulp_of_the_platform() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(18);
        let d = Uniform::new(-10.0, 10.0).unwrap();
        for _ in 0..200_000 {
            let x: f64 = d.sample(&mut rng);
            let ((s, c), (ps, pc)) = (sin_cos(x), x.sin_cos());
            assert!(ulps(s, ps) <= 1 && ulps(c, pc) <= 1, "x = {x:e}");
        }
    }
}
