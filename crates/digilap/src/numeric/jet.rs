//! Second-order forward-mode automatic differentiation in three variables.

use super::Scalar;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A value with its exact gradient and Hessian with respect to `(x, y, z)`.
///
/// Arithmetic propagates first and second derivatives by the chain rule, so evaluating an
/// expression on `Jet::variable(..)` inputs yields `F`, `∇F` and `∇²F` exactly (to rounding).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// The value.
    pub v: f64,
    /// The gradient `∂/∂(x, y, z)`.
    pub g: [f64; 3],
    /// The symmetric Hessian `∂²/∂x_i∂x_j`.
    pub h: [[f64; 3]; 3],
}

impl Jet {
    /// The coordinate variable number `axis` (0 = x, 1 = y, 2 = z) at `value`.
    pub fn variable(axis: usize, value: f64) -> Jet {
        let mut g = [0.0; 3];
        g[axis] = 1.0;
        Jet {
            v: value,
            g,
            h: [[0.0; 3]; 3],
        }
    }

    /// The three coordinate variables at the point `p`.
    pub fn point(p: [f64; 3]) -> [Jet; 3] {
        [
            Jet::variable(0, p[0]),
            Jet::variable(1, p[1]),
            Jet::variable(2, p[2]),
        ]
    }

    /// Applies a scalar function with derivative `d1` and second derivative `d2` at `self.v`.
    fn chain(self, value: f64, d1: f64, d2: f64) -> Jet {
        let mut out = Jet {
            v: value,
            g: [0.0; 3],
            h: [[0.0; 3]; 3],
        };
        for i in 0..3 {
            out.g[i] = d1 * self.g[i];
            for j in 0..3 {
                out.h[i][j] = d1 * self.h[i][j] + d2 * self.g[i] * self.g[j];
            }
        }
        out
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        let mut r = self;
        r.v += o.v;
        for i in 0..3 {
            r.g[i] += o.g[i];
            for j in 0..3 {
                r.h[i][j] += o.h[i][j];
            }
        }
        r
    }
}

impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        self + (-o)
    }
}

impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        let mut r = self;
        r.v = -r.v;
        for i in 0..3 {
            r.g[i] = -r.g[i];
            for j in 0..3 {
                r.h[i][j] = -r.h[i][j];
            }
        }
        r
    }
}

impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        let mut r = Jet {
            v: self.v * o.v,
            g: [0.0; 3],
            h: [[0.0; 3]; 3],
        };
        for i in 0..3 {
            r.g[i] = self.g[i] * o.v + self.v * o.g[i];
            for j in 0..3 {
                r.h[i][j] = self.h[i][j] * o.v
                    + self.v * o.h[i][j]
                    + self.g[i] * o.g[j]
                    + self.g[j] * o.g[i];
            }
        }
        r
    }
}

impl Div for Jet {
    type Output = Jet;
    fn div(self, o: Jet) -> Jet {
        // a / b = a · (1/b); 1/b has derivatives −1/b², 2/b³.
        let inv = 1.0 / o.v;
        self * o.chain(inv, -inv * inv, 2.0 * inv * inv * inv)
    }
}

impl Scalar for Jet {
    fn constant(c: f64) -> Self {
        Jet {
            v: c,
            g: [0.0; 3],
            h: [[0.0; 3]; 3],
        }
    }
    fn powi(self, n: i32) -> Self {
        match n {
            0 => Jet::constant(1.0),
            1 => self,
            _ => {
                let nf = f64::from(n);
                self.chain(
                    self.v.powi(n),
                    nf * self.v.powi(n - 1),
                    nf * (nf - 1.0) * self.v.powi(n - 2),
                )
            }
        }
    }
    fn powf(self, e: Self) -> Self {
        (e * self.ln()).exp()
    }
    fn sin(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(s, c, -s)
    }
    fn cos(self) -> Self {
        let (s, c) = self.v.sin_cos();
        self.chain(c, -s, -c)
    }
    fn tan(self) -> Self {
        let t = self.v.tan();
        let d1 = 1.0 + t * t;
        self.chain(t, d1, 2.0 * t * d1)
    }
    fn exp(self) -> Self {
        let e = self.v.exp();
        self.chain(e, e, e)
    }
    fn ln(self) -> Self {
        let inv = 1.0 / self.v;
        self.chain(self.v.ln(), inv, -inv * inv)
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s, -0.25 / (s * self.v))
    }
    fn abs(self) -> Self {
        if self.v < 0.0 {
            -self
        } else {
            self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn product_rule_and_chain_rule_match_closed_forms() {
        // F = x²·y + sin(z) at (1.5, -2, 0.3)
        let [x, y, z] = Jet::point([1.5, -2.0, 0.3]);
        let f = x.powi(2) * y + z.sin();
        assert!((f.v - (2.25 * -2.0 + 0.3f64.sin())).abs() < 1e-15);
        assert_eq!(f.g[0], 2.0 * 1.5 * -2.0);
        assert_eq!(f.g[1], 2.25);
        assert!((f.g[2] - 0.3f64.cos()).abs() < 1e-15);
        assert_eq!(f.h[0][0], 2.0 * -2.0);
        assert_eq!(f.h[0][1], 3.0);
        assert_eq!(f.h[1][0], 3.0);
        assert!((f.h[2][2] + 0.3f64.sin()).abs() < 1e-15);
        assert_eq!(f.h[1][1], 0.0);
    }

    #[test]
    fn quotient_and_sqrt() {
        // F = sqrt(x) / y at (4, 2): F = 1, F_x = 1/(2·2·2) = 1/8, F_y = -2/4 = -1/2,
        // F_xx = -1/(4·x^{3/2})/y = -1/64, F_xy = -1/(2 sqrt x y²) = -1/16, F_yy = 2 sqrt x / y³ = 1/2.
        let [x, y, _] = Jet::point([4.0, 2.0, 0.0]);
        let f = x.sqrt() / y;
        let close = |a: f64, b: f64| (a - b).abs() < 1e-15;
        assert!(close(f.v, 1.0));
        assert!(close(f.g[0], 0.125));
        assert!(close(f.g[1], -0.5));
        assert!(close(f.h[0][0], -1.0 / 64.0));
        assert!(close(f.h[0][1], -1.0 / 16.0));
        assert!(close(f.h[1][1], 0.5));
    }
}
