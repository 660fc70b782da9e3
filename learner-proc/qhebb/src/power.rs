//! `x^q` and `x^(1/q)` for a fixed exponent. The update runs ~6k powers and
//! ~18k roots per frame, so integer powers are multiplication chains and the
//! root is a branch-free polynomial `2^(log2(x) / q)` evaluated over whole
//! slices (vectorised; AVX-512 or AVX2 where the CPU has it, same bits
//! either way: no FMA, so every path rounds identically).

/// `x^e` for a fixed `e >= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Power {
    exp: f64,
    int: Option<i32>,
}

fn as_small_int(e: f64) -> Option<i32> {
    let r = e.round();
    ((e - r).abs() < 1e-12 && r.abs() <= 64.0).then_some(r as i32)
}

impl Power {
    pub(crate) fn new(exp: f64) -> Self {
        Self { exp, int: as_small_int(exp).filter(|n| *n >= 0) }
    }

    #[inline]
    pub(crate) fn apply(self, x: f64) -> f64 {
        match self.int {
            Some(0) => 1.0,
            Some(1) => x,
            Some(2) => x * x,
            Some(3) => x * x * x,
            Some(4) => {
                let x2 = x * x;
                x2 * x2
            }
            Some(8) => {
                let x2 = x * x;
                let x4 = x2 * x2;
                x4 * x4
            }
            Some(n) => {
                // Square-and-multiply: a few multiplications, no libm call.
                let (mut acc, mut base, mut n) = (1.0, x, n as u32);
                while n > 0 {
                    if n & 1 == 1 {
                        acc *= base;
                    }
                    base *= base;
                    n >>= 1;
                }
                acc
            }
            None => x.powf(self.exp),
        }
    }
}

/// `x^(1/q)` for a fixed `q > 0` and `x >= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Root {
    inv: f64,
    /// Polynomial path (2 <= q <= 15): subnormal inputs are multiplied by
    /// `2^(64 q)` first, which the result's exponent takes back (`-64`).
    poly: Option<f64>,
}

const SQRT_2: f64 = std::f64::consts::SQRT_2;
/// `1.5 * 2^52`: adding it rounds to an integer held in the low mantissa bits.
const ROUND_MAGIC: f64 = 6_755_399_441_055_744.0;
/// atanh series `ln(m) = 2 s (1 + s^2/3 + ... + s^16/17)`, `s = (m-1)/(m+1)`,
/// `|s| <= 0.172` for `m` in `[sqrt(1/2), sqrt(2)]`: truncation < 1e-15.
const LN_SERIES: [f64; 9] = [1.0, 1.0 / 3.0, 1.0 / 5.0, 1.0 / 7.0, 1.0 / 9.0, 1.0 / 11.0, 1.0 / 13.0, 1.0 / 15.0, 1.0 / 17.0];
/// Taylor series of `e^z` to `z^12 / 12!`, `|z| <= ln(2) / 2`: truncation < 2e-16.
const EXP_SERIES: [f64; 13] = [
    1.0,
    1.0,
    1.0 / 2.0,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5040.0,
    1.0 / 40320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
];

#[inline(always)]
fn horner<const N: usize>(x: f64, c: &[f64; N]) -> f64 {
    let mut acc = c[N - 1];
    for &ci in c[..N - 1].iter().rev() {
        acc = acc * x + ci;
    }
    acc
}

/// `x^(1/q)` as `2^(log2(x) / q)`, relative error ~3e-16 (8 + |log2 x|), no branches
/// (selects only), so that loops over it vectorise. `x >= 0`, `2 <= q <= 15`.
#[inline(always)]
fn root_poly(x: f64, inv_q: f64, sub_in: f64) -> f64 {
    let sub = x < f64::MIN_POSITIVE;
    let xs = if sub { x * sub_in } else { x };
    let bits = xs.to_bits();
    // Exponent as f64 without an int -> float conversion (AVX2 has none for i64).
    let e = f64::from_bits(0x4330_0000_0000_0000 | (bits >> 52)) - (4_503_599_627_370_496.0 + 1023.0);
    let m = f64::from_bits((bits & 0x000F_FFFF_FFFF_FFFF) | 0x3FF0_0000_0000_0000);
    let big = m > SQRT_2;
    let m = if big { m * 0.5 } else { m };
    let e = if big { e + 1.0 } else { e };
    let s = (m - 1.0) / (m + 1.0);
    let log2_m = 2.0 * std::f64::consts::LOG2_E * s * horner(s * s, &LN_SERIES);
    let y = (e + log2_m) * inv_q - if sub { 64.0 } else { 0.0 };
    let t = y + ROUND_MAGIC;
    let n = t - ROUND_MAGIC;
    let z = (y - n) * std::f64::consts::LN_2;
    let n_bits = (t.to_bits().wrapping_sub(ROUND_MAGIC.to_bits()).wrapping_add(1023)) << 52;
    let r = horner(z, &EXP_SERIES) * f64::from_bits(n_bits);
    if x > 0.0 {
        r
    } else {
        0.0
    }
}

fn roots_portable(v: &mut [f64], inv_q: f64, sub_in: f64) {
    for x in v {
        *x = root_poly(*x, inv_q, sub_in);
    }
}

/// The same loop compiled for AVX2 (no FMA: results stay bit-identical).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn roots_avx2(v: &mut [f64], inv_q: f64, sub_in: f64) {
    for x in v {
        *x = root_poly(*x, inv_q, sub_in);
    }
}

/// Eight lanes where the CPU has AVX-512 (again without FMA).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn roots_avx512(v: &mut [f64], inv_q: f64, sub_in: f64) {
    for x in v {
        *x = root_poly(*x, inv_q, sub_in);
    }
}

impl Root {
    pub(crate) fn new(q: f64) -> Self {
        let poly = (2.0..=15.0).contains(&q).then(|| 2f64.powf(64.0 * q));
        Self { inv: 1.0 / q, poly }
    }

    /// One root (the slice form is what the model uses).
    #[cfg(test)]
    fn apply(self, x: f64) -> f64 {
        match self.poly {
            Some(sub_in) => root_poly(x, self.inv, sub_in),
            None => x.powf(self.inv),
        }
    }

    /// Replaces every value of `v` by its root.
    pub(crate) fn apply_slice(self, v: &mut [f64]) {
        let Some(sub_in) = self.poly else {
            v.iter_mut().for_each(|x| *x = x.powf(self.inv));
            return;
        };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU supports AVX-512F (checked just above).
            unsafe { roots_avx512(v, self.inv, sub_in) };
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            unsafe { roots_avx2(v, self.inv, sub_in) };
            return;
        }
        roots_portable(v, self.inv, sub_in);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `log2(x) / q` rounds to an ulp of `log2(x)`: the relative error grows
    /// with `|log2 x|` (~1e-14 for the 1e-30 .. 1e30 the model uses, ~2e-13 at 1e-300).
    fn root_tolerance(x: f64) -> f64 {
        3e-16 * (8.0 + x.log2().abs())
    }

    #[test]
    fn fast_paths_match_powf() {
        for e in [0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 2.5, 12.0, 15.0, 17.0] {
            let (p, r) = (Power::new(e), Root::new(e));
            for x in [0.0, 5e-324, 1e-310, 2.3e-308, 1e-200, 1e-30, 0.003, 0.25, 0.7, 1.0, 1.41, 1.9, 1e30, 1e250] {
                let want = f64::powf(x, e);
                if !want.is_finite() {
                    continue;
                }
                assert!((p.apply(x) - want).abs() <= 1e-13 * want, "{x}^{e}: {} vs {want}", p.apply(x));
                let want = f64::powf(x, 1.0 / e);
                if !want.is_finite() {
                    continue;
                }
                // Subnormal inputs carry fewer significant bits: a looser bound there.
                let tol = if x < f64::MIN_POSITIVE { 1e-6 } else { root_tolerance(x) };
                assert!((r.apply(x) - want).abs() <= tol * want, "{x}^(1/{e}): {} vs {want}", r.apply(x));
            }
        }
    }

    #[test]
    fn slice_roots_match_scalar_and_powf_densely() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let xs: Vec<f64> = (0..20_000)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                // Log-uniform over [2^-1000, 2^100].
                let u = (state >> 11) as f64 / (1u64 << 53) as f64;
                (u * 1100.0 - 1000.0).exp2()
            })
            .collect();
        for q in [2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0] {
            let r = Root::new(q);
            let mut v = xs.clone();
            r.apply_slice(&mut v);
            for (&x, &got) in xs.iter().zip(&v) {
                assert_eq!(got.to_bits(), r.apply(x).to_bits(), "slice and scalar differ at {x}");
                let want = x.powf(1.0 / q);
                assert!((got - want).abs() <= root_tolerance(x) * want, "{x}^(1/{q}): {got} vs {want}");
            }
        }
    }
}
