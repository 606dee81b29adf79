//! Interval arithmetic for certified enclosures of a function's range over a box.
//!
//! Rounding is to nearest, not outward: enclosures are exact up to a few ulps. Callers that decide
//! signs from an enclosure (the digitizer) keep a relative safety margin above that error.

use super::Scalar;
use std::f64::consts::PI;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A closed interval `[lo, hi]`; `lo > hi` never occurs, NaN bounds mean "no information".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

impl Interval {
    /// The whole real line (no information).
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `[lo, hi]` (bounds are swapped when given in the wrong order).
    pub fn new(lo: f64, hi: f64) -> Interval {
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval { lo: hi, hi: lo }
        }
    }

    /// Whether the interval carries no usable information (a NaN bound).
    pub fn is_undefined(&self) -> bool {
        self.lo.is_nan() || self.hi.is_nan()
    }

    /// Whether `0 ∈ [lo, hi]`.
    pub fn contains_zero(&self) -> bool {
        self.lo <= 0.0 && self.hi >= 0.0
    }

    /// The largest absolute value in the interval.
    pub fn magnitude(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    fn hull(values: &[f64]) -> Interval {
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for &v in values {
            if v.is_nan() {
                return Interval::ENTIRE;
            }
            lo = lo.min(v);
            hi = hi.max(v);
        }
        Interval { lo, hi }
    }

    /// Image under a monotone non-decreasing function.
    fn monotone(self, f: impl Fn(f64) -> f64) -> Interval {
        Interval::new(f(self.lo), f(self.hi))
    }

    /// Image under a 1-Lipschitz bounded function (sin, cos) by the mean-value theorem.
    fn lipschitz_unit(self, f: impl Fn(f64) -> f64) -> Interval {
        let half = 0.5 * (self.hi - self.lo);
        if half.is_nan() || half >= PI {
            return Interval::new(-1.0, 1.0);
        }
        let m = f(0.5 * (self.lo + self.hi));
        Interval::new((m - half).max(-1.0), (m + half).min(1.0))
    }
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        Interval::hull(&[self.lo + o.lo, self.hi + o.hi])
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, o: Interval) -> Interval {
        Interval::hull(&[self.lo - o.hi, self.hi - o.lo])
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        // 0·∞ is NaN; with finite operands this cannot happen.
        Interval::hull(&p)
    }
}

impl Div for Interval {
    type Output = Interval;
    fn div(self, o: Interval) -> Interval {
        if o.contains_zero() {
            return Interval::ENTIRE;
        }
        self * Interval::new(1.0 / o.hi, 1.0 / o.lo)
    }
}

impl Scalar for Interval {
    fn constant(c: f64) -> Self {
        Interval { lo: c, hi: c }
    }
    fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Interval::constant(1.0);
        }
        if n < 0 {
            return Interval::constant(1.0) / self.powi(-n);
        }
        if n % 2 == 1 {
            self.monotone(|v| v.powi(n))
        } else if self.lo >= 0.0 {
            self.monotone(|v| v.powi(n))
        } else if self.hi <= 0.0 {
            Interval::new(self.hi.powi(n), self.lo.powi(n))
        } else {
            Interval::new(0.0, self.magnitude().powi(n))
        }
    }
    fn powf(self, e: Self) -> Self {
        (e * self.ln()).exp()
    }
    fn sin(self) -> Self {
        self.lipschitz_unit(f64::sin)
    }
    fn cos(self) -> Self {
        self.lipschitz_unit(f64::cos)
    }
    fn tan(self) -> Self {
        Interval::ENTIRE
    }
    fn exp(self) -> Self {
        self.monotone(f64::exp)
    }
    fn ln(self) -> Self {
        if self.hi <= 0.0 {
            return Interval {
                lo: f64::NAN,
                hi: f64::NAN,
            };
        }
        Interval::new(
            if self.lo <= 0.0 {
                f64::NEG_INFINITY
            } else {
                self.lo.ln()
            },
            self.hi.ln(),
        )
    }
    fn sqrt(self) -> Self {
        if self.hi < 0.0 {
            return Interval {
                lo: f64::NAN,
                hi: f64::NAN,
            };
        }
        Interval::new(self.lo.max(0.0).sqrt(), self.hi.sqrt())
    }
    fn abs(self) -> Self {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Interval::new(0.0, self.magnitude())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn even_powers_of_intervals_straddling_zero() {
        let i = Interval::new(-2.0, 1.0);
        assert_eq!(i.powi(2), Interval::new(0.0, 4.0));
        assert_eq!(i.powi(3), Interval::new(-8.0, 1.0));
        assert_eq!((i * i), Interval::new(-2.0, 4.0));
    }

    #[test]
    fn enclosures_contain_sampled_values() {
        let x = Interval::new(-0.7, 1.3);
        let f = |v: f64| (v * v - 0.5 * v).sin() + (v * 0.3).exp() - v.abs();
        let fi = (x * x - Interval::constant(0.5) * x).sin() + (x * Interval::constant(0.3)).exp()
            - x.abs();
        for k in 0..=200 {
            let v = -0.7 + 2.0 * f64::from(k) / 200.0;
            let y = f(v);
            assert!(
                y >= fi.lo - 1e-12 && y <= fi.hi + 1e-12,
                "{y} not in {fi:?}"
            );
        }
    }

    #[test]
    fn division_by_interval_containing_zero_gives_no_information() {
        let r = Interval::constant(1.0) / Interval::new(-1.0, 1.0);
        assert_eq!(r, Interval::ENTIRE);
    }
}
