//! Number types shared by the expression evaluator and the shapes: plain `f64`, second-order
//! jets ([`Jet`]: value, gradient, Hessian) and intervals ([`Interval`]) for certified bounds.

pub(crate) mod fft3;
mod interval;
mod jet;
pub(crate) mod timing;
pub mod vec3;

pub use interval::Interval;
pub use jet::Jet;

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
