//! Selection rules: which voxels of an [`Image`](super::Image) are inside.
//!
//! One definition of "inside" for the whole library: a threshold interval with explicit
//! open/closed ends (DGtal's convention `]lo, hi]` is [`Selection::dgtal`]), a set of labels, or
//! "non-zero" (the historical rule of `.vol` files and byte masks, which is `]0, max]` for
//! unsigned data). NaN is never inside.

use crate::error::{Error, Result};

/// One end of a threshold interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// No bound on this side.
    Unbounded,
    /// The end value is inside (`[lo` or `hi]`).
    Closed(f64),
    /// The end value is outside (`]lo` or `hi[`).
    Open(f64),
}

/// Which voxels are inside.
#[derive(Clone, Debug, PartialEq)]
pub enum Selection {
    /// Every voxel whose value is not 0 (and not NaN): the default of `.vol` files and masks.
    NonZero,
    /// Values in the interval `lo .. hi`, each end open, closed or unbounded.
    Threshold {
        /// The lower end.
        lo: Bound,
        /// The upper end.
        hi: Bound,
    },
    /// Values equal to one of these labels (integers; a float voxel must equal one exactly).
    Labels(Vec<i64>),
}

impl Selection {
    /// DGtal's threshold convention `]lo, hi]` (`volBoundary2obj -m lo -M hi`; its default is
    /// `]128, 255]`).
    pub fn dgtal(lo: f64, hi: f64) -> Selection {
        Selection::Threshold {
            lo: Bound::Open(lo),
            hi: Bound::Closed(hi),
        }
    }

    /// `value ≥ lo`.
    pub fn at_least(lo: f64) -> Selection {
        Selection::Threshold {
            lo: Bound::Closed(lo),
            hi: Bound::Unbounded,
        }
    }

    /// Checks the rule: finite ends (NaN is refused), `lo ≤ hi`, at least one label.
    pub fn check(&self) -> Result<()> {
        match self {
            Selection::NonZero => Ok(()),
            Selection::Threshold { lo, hi } => {
                let value = |b: &Bound| match b {
                    Bound::Unbounded => None,
                    Bound::Open(v) | Bound::Closed(v) => Some(*v),
                };
                for v in [value(lo), value(hi)].into_iter().flatten() {
                    if v.is_nan() {
                        return Err(Error::InvalidArgument("a threshold end is NaN".into()));
                    }
                }
                if let (Some(a), Some(b)) = (value(lo), value(hi)) {
                    if a > b {
                        return Err(Error::InvalidArgument(format!(
                            "threshold interval with lower end {a} above upper end {b}"
                        )));
                    }
                }
                Ok(())
            }
            Selection::Labels(labels) if labels.is_empty() => Err(Error::InvalidArgument(
                "a label selection needs at least one label".into(),
            )),
            Selection::Labels(_) => Ok(()),
        }
    }

    /// Whether a voxel of value `v` is inside (never for NaN).
    #[inline]
    pub fn contains(&self, v: f64) -> bool {
        if v.is_nan() {
            return false;
        }
        match self {
            Selection::NonZero => v != 0.0,
            Selection::Threshold { lo, hi } => {
                let above = match *lo {
                    Bound::Unbounded => true,
                    Bound::Closed(a) => v >= a,
                    Bound::Open(a) => v > a,
                };
                let below = match *hi {
                    Bound::Unbounded => true,
                    Bound::Closed(b) => v <= b,
                    Bound::Open(b) => v < b,
                };
                above && below
            }
            Selection::Labels(labels) => {
                v.fract() == 0.0 && v.abs() < 9.0e15 && labels.contains(&(v as i64))
            }
        }
    }

    /// Parses `LO,HI` as DGtal's `]LO, HI]`, `LO,` as `]LO, ∞[`, `,HI` as `]−∞, HI]`.
    pub fn parse_threshold(text: &str) -> Result<Selection> {
        let (lo, hi) = text.split_once(',').ok_or_else(|| {
            Error::Parse(format!(
                "threshold '{text}': expected LO,HI (DGtal's ]LO, HI])"
            ))
        })?;
        let number = |s: &str| -> Result<Option<f64>> {
            let s = s.trim();
            if s.is_empty() {
                return Ok(None);
            }
            s.parse::<f64>()
                .map(Some)
                .map_err(|_| Error::Parse(format!("threshold '{text}': '{s}' is not a number")))
        };
        let selection = Selection::Threshold {
            lo: number(lo)?.map_or(Bound::Unbounded, Bound::Open),
            hi: number(hi)?.map_or(Bound::Unbounded, Bound::Closed),
        };
        selection.check()?;
        Ok(selection)
    }

    /// A description such as `]128, 255]`, `labels {1, 3}` or `non-zero`.
    pub fn describe(&self) -> String {
        match self {
            Selection::NonZero => "non-zero".into(),
            Selection::Threshold { lo, hi } => {
                let lo = match lo {
                    Bound::Unbounded => "]−∞".to_string(),
                    Bound::Closed(v) => format!("[{v}"),
                    Bound::Open(v) => format!("]{v}"),
                };
                let hi = match hi {
                    Bound::Unbounded => "+∞[".to_string(),
                    Bound::Closed(v) => format!("{v}]"),
                    Bound::Open(v) => format!("{v}["),
                };
                format!("{lo}, {hi}")
            }
            Selection::Labels(l) => format!(
                "labels {{{}}}",
                l.iter()
                    .map(|v| v.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dgtal_convention_is_open_below_closed_above() {
        let s = Selection::dgtal(128.0, 255.0);
        assert!(!s.contains(128.0) && s.contains(128.5) && s.contains(255.0));
        assert!(!s.contains(255.5) && !s.contains(f64::NAN));
        assert_eq!(s.describe(), "]128, 255]");
        assert_eq!(Selection::parse_threshold("128,255").unwrap(), s);
        let open_top = Selection::parse_threshold("0,").unwrap();
        assert!(open_top.contains(1e300) && !open_top.contains(0.0));
        assert!(Selection::parse_threshold("3,1").is_err());
        assert!(Selection::parse_threshold("a,1").is_err());
        assert!(Selection::parse_threshold("nan,1").is_err());
        assert!(Selection::parse_threshold("12").is_err());
    }

    #[test]
    fn labels_and_non_zero() {
        let l = Selection::Labels(vec![1, 3]);
        assert!(l.contains(1.0) && l.contains(3.0) && !l.contains(2.0) && !l.contains(1.5));
        assert!(!l.contains(f64::NAN) && !l.contains(f64::INFINITY));
        assert!(Selection::Labels(Vec::new()).check().is_err());
        assert!(Selection::NonZero.contains(-2.0) && !Selection::NonZero.contains(0.0));
        assert!(!Selection::NonZero.contains(f64::NAN));
        assert!(Selection::at_least(2.0).contains(2.0));
    }
}
