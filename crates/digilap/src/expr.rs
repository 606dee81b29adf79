//! Text expressions in `x`, `y`, `z`: parsed once, evaluated as values, exact jets (gradient and
//! Hessian) or interval enclosures.
//!
//! Grammar (usual precedence; `^` is right-associative and binds tighter than unary minus, so
//! `-x^2 = -(x^2)`):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('+' | '-') unary | power
//! power   := primary ('^' unary)?
//! primary := number | 'x' | 'y' | 'z' | 'pi' | 'e' | func '(' expr ')' | '(' expr ')'
//! func    := sin | cos | tan | exp | log | ln | sqrt | abs
//! ```
//!
//! An integer exponent (`x^4`) is evaluated by repeated multiplication semantics (`powi`), so
//! polynomials are exact and defined for negative bases; any other exponent is `exp(e·ln b)`.
//! Parsing is linear in the length of the text; input longer than [`MAX_EXPRESSION_LEN`] bytes or
//! nested deeper than [`MAX_NESTING`] is rejected.

use crate::error::{Error, Result};
use crate::numeric::{Interval, Jet, Scalar};

/// Longest accepted expression text, in bytes.
pub const MAX_EXPRESSION_LEN: usize = 16 * 1024;
/// Deepest accepted nesting of parentheses and unary operators.
pub const MAX_NESTING: usize = 256;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Const(f64),
    Var(u8),
    Add,
    Sub,
    Mul,
    Div,
    Neg,
    PowI(i32),
    PowF,
    Func(Func),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Func {
    Sin,
    Cos,
    Tan,
    Exp,
    Ln,
    Sqrt,
    Abs,
}

/// A parsed expression of `(x, y, z)`, stored as a postfix program.
#[derive(Clone, Debug, PartialEq)]
pub struct Expr {
    text: String,
    program: Vec<Op>,
    max_stack: usize,
}

impl Expr {
    /// Parses `text`. Errors name the byte offset of the problem.
    pub fn parse(text: &str) -> Result<Expr> {
        if text.len() > MAX_EXPRESSION_LEN {
            return Err(Error::Parse(format!(
                "expression longer than {MAX_EXPRESSION_LEN} bytes"
            )));
        }
        let mut p = Parser {
            src: text.as_bytes(),
            pos: 0,
            depth: 0,
            out: Vec::new(),
        };
        p.expr()?;
        p.skip_ws();
        if p.pos != p.src.len() {
            return Err(p.error("unexpected trailing input"));
        }
        let max_stack = stack_depth(&p.out);
        Ok(Expr {
            text: text.trim().to_string(),
            program: p.out,
            max_stack,
        })
    }

    /// The source text (trimmed).
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Evaluates the expression with the given variable values, in any [`Scalar`] type.
    pub fn eval<T: Scalar>(&self, vars: [T; 3]) -> T {
        let mut stack: Vec<T> = Vec::with_capacity(self.max_stack);
        for op in &self.program {
            let v = match *op {
                Op::Const(c) => T::constant(c),
                Op::Var(i) => vars[usize::from(i)],
                Op::Neg => -pop(&mut stack),
                Op::PowI(n) => pop(&mut stack).powi(n),
                Op::Func(f) => {
                    let a = pop(&mut stack);
                    match f {
                        Func::Sin => a.sin(),
                        Func::Cos => a.cos(),
                        Func::Tan => a.tan(),
                        Func::Exp => a.exp(),
                        Func::Ln => a.ln(),
                        Func::Sqrt => a.sqrt(),
                        Func::Abs => a.abs(),
                    }
                }
                Op::Add | Op::Sub | Op::Mul | Op::Div | Op::PowF => {
                    let b = pop(&mut stack);
                    let a = pop(&mut stack);
                    match *op {
                        Op::Add => a + b,
                        Op::Sub => a - b,
                        Op::Mul => a * b,
                        Op::Div => a / b,
                        _ => a.powf(b),
                    }
                }
            };
            stack.push(v);
        }
        pop(&mut stack)
    }

    /// The value at `p`.
    pub fn value(&self, p: [f64; 3]) -> f64 {
        self.eval(p)
    }

    /// Value, gradient and Hessian at `p` (exact forward-mode differentiation).
    pub fn jet(&self, p: [f64; 3]) -> Jet {
        self.eval(Jet::point(p))
    }

    /// An enclosure of the range over the box `[lo, hi]`.
    pub fn interval(&self, lo: [f64; 3], hi: [f64; 3]) -> Interval {
        self.eval([
            Interval::new(lo[0], hi[0]),
            Interval::new(lo[1], hi[1]),
            Interval::new(lo[2], hi[2]),
        ])
    }
}

fn pop<T>(stack: &mut Vec<T>) -> T {
    // The parser only emits well-formed programs: every operator finds its operands.
    stack.pop().expect("well-formed postfix program")
}

fn stack_depth(program: &[Op]) -> usize {
    let (mut depth, mut max) = (0usize, 0usize);
    for op in program {
        match op {
            Op::Const(_) | Op::Var(_) => depth += 1,
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::PowF => depth -= 1,
            Op::Neg | Op::PowI(_) | Op::Func(_) => {}
        }
        max = max.max(depth);
    }
    max
}

struct Parser<'a> {
    src: &'a [u8],
    pos: usize,
    depth: usize,
    out: Vec<Op>,
}

impl Parser<'_> {
    fn error(&self, what: &str) -> Error {
        Error::Parse(format!("{what} at byte {} of expression", self.pos))
    }

    fn skip_ws(&mut self) {
        while self.pos < self.src.len() && self.src[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.src.get(self.pos).copied()
    }

    fn enter(&mut self) -> Result<()> {
        self.depth += 1;
        if self.depth > MAX_NESTING {
            return Err(self.error("expression nested too deeply"));
        }
        Ok(())
    }

    fn expr(&mut self) -> Result<()> {
        self.term()?;
        while let Some(c @ (b'+' | b'-')) = self.peek() {
            self.pos += 1;
            self.term()?;
            self.out.push(if c == b'+' { Op::Add } else { Op::Sub });
        }
        Ok(())
    }

    fn term(&mut self) -> Result<()> {
        self.unary()?;
        while let Some(c @ (b'*' | b'/')) = self.peek() {
            self.pos += 1;
            self.unary()?;
            self.out.push(if c == b'*' { Op::Mul } else { Op::Div });
        }
        Ok(())
    }

    fn unary(&mut self) -> Result<()> {
        self.enter()?;
        match self.peek() {
            Some(b'-') => {
                self.pos += 1;
                self.unary()?;
                self.out.push(Op::Neg);
            }
            Some(b'+') => {
                self.pos += 1;
                self.unary()?;
            }
            _ => self.power()?,
        }
        self.depth -= 1;
        Ok(())
    }

    fn power(&mut self) -> Result<()> {
        self.primary()?;
        if self.peek() == Some(b'^') {
            self.pos += 1;
            let start = self.out.len();
            self.unary()?;
            // A constant integer exponent becomes an exact integer power.
            if self.out.len() == start + 1 {
                if let Op::Const(c) = self.out[start] {
                    if c.fract() == 0.0 && c.abs() <= 1024.0 {
                        self.out.truncate(start);
                        self.out.push(Op::PowI(c as i32));
                        return Ok(());
                    }
                }
            }
            self.out.push(Op::PowF);
        }
        Ok(())
    }

    fn primary(&mut self) -> Result<()> {
        match self.peek() {
            None => Err(self.error("unexpected end of expression")),
            Some(b'(') => {
                self.pos += 1;
                self.enter()?;
                self.expr()?;
                self.depth -= 1;
                if self.peek() != Some(b')') {
                    return Err(self.error("expected ')'"));
                }
                self.pos += 1;
                Ok(())
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() => self.identifier(),
            Some(_) => Err(self.error("unexpected character")),
        }
    }

    fn number(&mut self) -> Result<()> {
        let start = self.pos;
        let s = self.src;
        let digits = |p: &mut usize| {
            while *p < s.len() && s[*p].is_ascii_digit() {
                *p += 1;
            }
        };
        digits(&mut self.pos);
        if self.pos < s.len() && s[self.pos] == b'.' {
            self.pos += 1;
            digits(&mut self.pos);
        }
        if self.pos < s.len() && (s[self.pos] == b'e' || s[self.pos] == b'E') {
            let mut q = self.pos + 1;
            if q < s.len() && (s[q] == b'+' || s[q] == b'-') {
                q += 1;
            }
            if q < s.len() && s[q].is_ascii_digit() {
                self.pos = q;
                digits(&mut self.pos);
            }
        }
        let text = std::str::from_utf8(&s[start..self.pos]).unwrap_or("");
        let value: f64 = text
            .parse()
            .map_err(|_| Error::Parse(format!("invalid number '{text}' at byte {start}")))?;
        self.out.push(Op::Const(value));
        Ok(())
    }

    fn identifier(&mut self) -> Result<()> {
        let start = self.pos;
        while self.pos < self.src.len()
            && (self.src[self.pos].is_ascii_alphanumeric() || self.src[self.pos] == b'_')
        {
            self.pos += 1;
        }
        let name = std::str::from_utf8(&self.src[start..self.pos]).unwrap_or("");
        let func = match name {
            "x" => return self.push(Op::Var(0)),
            "y" => return self.push(Op::Var(1)),
            "z" => return self.push(Op::Var(2)),
            "pi" => return self.push(Op::Const(std::f64::consts::PI)),
            "e" => return self.push(Op::Const(std::f64::consts::E)),
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "exp" => Func::Exp,
            "log" | "ln" => Func::Ln,
            "sqrt" => Func::Sqrt,
            "abs" => Func::Abs,
            _ => {
                return Err(Error::Parse(format!(
                    "unknown name '{name}' at byte {start} (variables x, y, z; constants pi, e; \
                     functions sin cos tan exp log sqrt abs)"
                )))
            }
        };
        if self.peek() != Some(b'(') {
            return Err(self.error("expected '(' after function name"));
        }
        self.primary()?;
        self.out.push(Op::Func(func));
        Ok(())
    }

    fn push(&mut self, op: Op) -> Result<()> {
        self.out.push(op);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn val(s: &str, p: [f64; 3]) -> f64 {
        Expr::parse(s).unwrap().value(p)
    }

    #[test]
    fn precedence_and_associativity() {
        assert_eq!(val("1 + 2 * 3", [0.0; 3]), 7.0);
        assert_eq!(val("2 ^ 3 ^ 2", [0.0; 3]), 512.0);
        assert_eq!(val("-x^2", [3.0, 0.0, 0.0]), -9.0);
        assert_eq!(val("(x - y) / z", [7.0, 1.0, 2.0]), 3.0);
        assert_eq!(val("x*y+z", [2.0, 3.0, 4.0]), 10.0);
        assert_eq!(val("1e-3 * 2.5E2", [0.0; 3]), 0.25);
        assert_eq!(val("x^-2", [2.0, 0.0, 0.0]), 0.25);
        assert!((val("cos(pi) + exp(0) + log(e)", [0.0; 3]) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn integer_powers_of_negative_bases_are_defined() {
        assert_eq!(val("x^3", [-2.0, 0.0, 0.0]), -8.0);
        assert_eq!(
            val("x^4 + y^4 + z^4", [-1.0, 2.0, -0.5]),
            1.0 + 16.0 + 0.0625
        );
    }

    #[test]
    fn jets_of_goursat_match_hand_derivatives() {
        let e = Expr::parse("x^4 + y^4 + z^4 - 5*(x^2 + y^2 + z^2) + 11.8").unwrap();
        let p = [0.5, -1.0, 2.0];
        let j = e.jet(p);
        for i in 0..3 {
            assert!((j.g[i] - (4.0 * p[i].powi(3) - 10.0 * p[i])).abs() < 1e-13);
            assert!((j.h[i][i] - (12.0 * p[i] * p[i] - 10.0)).abs() < 1e-13);
        }
        assert_eq!(j.h[0][1], 0.0);
    }

    #[test]
    fn malformed_input_is_an_error_not_a_panic() {
        for bad in [
            "", "x +", "(x", "x)", "foo(x)", "sin x", "2 ** 3", "x $ y", "1..2", "sin()",
        ] {
            assert!(Expr::parse(bad).is_err(), "{bad:?} should not parse");
        }
        let deep = "(".repeat(10_000) + "x" + &")".repeat(10_000);
        assert!(Expr::parse(&deep).is_err());
        let long = "x+".repeat(MAX_EXPRESSION_LEN) + "x";
        assert!(Expr::parse(&long).is_err());
    }

    #[test]
    fn interval_encloses_values_on_box() {
        let e = Expr::parse("x^2*y - sin(z) + sqrt(x + 2)").unwrap();
        let (lo, hi) = ([-1.0, 0.5, -0.2], [0.5, 1.5, 0.4]);
        let i = e.interval(lo, hi);
        for a in 0..=10 {
            for b in 0..=10 {
                for c in 0..=10 {
                    let t = |k: usize, s: i32| lo[k] + (hi[k] - lo[k]) * f64::from(s) / 10.0;
                    let v = e.value([t(0, a), t(1, b), t(2, c)]);
                    assert!(v >= i.lo - 1e-12 && v <= i.hi + 1e-12);
                }
            }
        }
    }
}
