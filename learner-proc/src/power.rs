//! `x^q` and `x^(1/q)` for a fixed exponent, with the integer cases of the
//! tuning grid (q = 3..9, kappa = 1, 2, 4, 8) on fast paths: the update runs
//! ~18k of each per frame and `powf` alone would eat the frame budget.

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
        Self { exp, int: as_small_int(exp) }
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
            Some(n) => x.powi(n),
            None => x.powf(self.exp),
        }
    }
}

/// `x^(1/q)` for a fixed `q > 0` and `x >= 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Root {
    inv: f64,
    int: Option<i32>,
}

impl Root {
    pub(crate) fn new(q: f64) -> Self {
        Self { inv: 1.0 / q, int: as_small_int(q) }
    }

    #[inline]
    pub(crate) fn apply(self, x: f64) -> f64 {
        match self.int {
            Some(1) => x,
            Some(2) => x.sqrt(),
            Some(3) => x.cbrt(),
            Some(4) => x.sqrt().sqrt(),
            Some(6) => x.sqrt().cbrt(),
            Some(8) => x.sqrt().sqrt().sqrt(),
            Some(9) => x.cbrt().cbrt(),
            _ => x.powf(self.inv),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_paths_match_powf() {
        for e in [0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 2.5, 12.0] {
            let (p, r) = (Power::new(e), Root::new(e));
            for x in [0.0, 1e-30, 0.003, 0.25, 0.7, 1.0, 1.9] {
                let want = f64::powf(x, e);
                assert!((p.apply(x) - want).abs() <= 1e-13 * want.max(1e-300), "{x}^{e}");
                let want = f64::powf(x, 1.0 / e);
                assert!((r.apply(x) - want).abs() <= 1e-13 * want.max(1e-300), "{x}^(1/{e})");
            }
        }
    }
}
