//! Number types shared by the expression evaluator and the shapes: plain `f64`, second-order
//! jets ([`Jet`]: value, gradient, Hessian) and intervals ([`Interval`]) for certified bounds.

pub(crate) mod fft3;
mod interval;
mod jet;
/// Phase timing (the `timing` feature): the eigensolver crate's clock, shared.
pub(crate) mod timing {
    pub(crate) use digilap_dense_eigen::timing::PhaseClock;
}
pub mod vec3;

pub use interval::Interval;
pub use jet::Jet;

/// SplitMix64: a fixed, documented pseudo-random sequence for a seed (the eigensolver's
/// starting vectors, the `spheres` shape's centres), the same on every machine.
pub(crate) struct SplitMix(pub(crate) u64);

impl SplitMix {
    /// The next value, uniform in `[0, 1)` (53 bits).
    pub(crate) fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The operations an expression needs, implemented by `f64`, [`Jet`] and [`Interval`], so that one
/// evaluator serves values, exact derivatives and enclosures.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// The constant `c` (zero derivatives, degenerate interval).
    fn constant(c: f64) -> Self;
    /// `self^n` for an integer exponent (exact for polynomials).
    fn powi(self, n: i32) -> Self;
    /// `self^e` for a real exponent, defined as `exp(e·ln self)`.
    fn powf(self, e: Self) -> Self;
    /// Sine (radians).
    fn sin(self) -> Self;
    /// Cosine (radians).
    fn cos(self) -> Self;
    /// Tangent (radians).
    fn tan(self) -> Self;
    /// Natural exponential.
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value (not differentiable at 0: the jet uses the sign of the value).
    fn abs(self) -> Self;
}

impl Scalar for f64 {
    fn constant(c: f64) -> Self {
        c
    }
    fn powi(self, n: i32) -> Self {
        f64::powi(self, n)
    }
    fn powf(self, e: Self) -> Self {
        f64::powf(self, e)
    }
    fn sin(self) -> Self {
        f64::sin(self)
    }
    fn cos(self) -> Self {
        f64::cos(self)
    }
    fn tan(self) -> Self {
        f64::tan(self)
    }
    fn exp(self) -> Self {
        f64::exp(self)
    }
    fn ln(self) -> Self {
        f64::ln(self)
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn abs(self) -> Self {
        f64::abs(self)
    }
}
