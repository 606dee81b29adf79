//! A shape given by a text expression `f(x, y, z) ≤ 0` (e.g. DGtal's polynomial shapes).

use super::{project_newton, Aabb, ImplicitShape};
use crate::error::{Error, Result};
use crate::expr::Expr;
use crate::numeric::Interval;

/// The solid `EXPR ≤ 0`, with exact derivatives by forward differentiation of the expression.
///
/// The projection is [`project_newton`]; interval enclosures come from the expression, so the
/// digitizer skips certainly-inside and certainly-outside boxes. The bounding box defaults to
/// `[−10, 10]³` (DGtal's default for polynomial shapes); use [`with_bounds`](Self::with_bounds)
/// for other extents.
#[derive(Clone, Debug)]
pub struct ExpressionShape {
    expr: Expr,
    bounds: Aabb,
    scale: f64,
}

impl ExpressionShape {
    /// Parses `text` as the implicit function.
    pub fn parse(text: &str) -> Result<ExpressionShape> {
        if text.trim().is_empty() {
            return Err(Error::Parse("empty expression for poly shape".into()));
        }
        let expr = Expr::parse(text)?;
        Ok(ExpressionShape {
            expr,
            bounds: Aabb {
                min: [-10.0; 3],
                max: [10.0; 3],
            },
            scale: 10.0,
        })
    }

    /// The same shape with another bounding box (finite, non-empty).
    pub fn with_bounds(mut self, bounds: Aabb) -> Result<ExpressionShape> {
        for i in 0..3 {
            if !(bounds.min[i].is_finite() && bounds.max[i].is_finite())
                || bounds.min[i] >= bounds.max[i]
            {
                return Err(Error::InvalidArgument(format!(
                    "invalid bounding box {bounds:?}"
                )));
            }
        }
        self.scale = (0..3)
            .map(|i| bounds.max[i] - bounds.min[i])
            .fold(0.0, f64::max);
        self.bounds = bounds;
        Ok(self)
    }

    /// The expression.
    pub fn expr(&self) -> &Expr {
        &self.expr
    }
}

impl ImplicitShape for ExpressionShape {
    fn describe(&self) -> String {
        format!("poly:{}", self.expr.text())
    }

    fn value(&self, x: [f64; 3]) -> f64 {
        self.expr.value(x)
    }

    fn gradient(&self, x: [f64; 3]) -> [f64; 3] {
        self.expr.jet(x).g
    }

    fn hessian(&self, x: [f64; 3]) -> [[f64; 3]; 3] {
        self.expr.jet(x).h
    }

    fn project(&self, x: [f64; 3]) -> [f64; 3] {
        project_newton(self, x, self.scale).point
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }

    fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        self.expr.interval(lo, hi)
    }
}
