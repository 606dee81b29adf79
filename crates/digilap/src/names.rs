//! One name table per enumeration: the names the command line, the C ABI's messages and Python
//! use for each value, with a one-line description, so that `FromStr` and `Display` (and a
//! front end's list of choices) all read the same table.

use crate::error::{Error, Result};

/// An enumeration of plain values with one name table.
///
/// Implemented with [`named!`](crate::named), which also derives `FromStr` (an unknown name is
/// [`Error::Parse`] listing the valid ones) and `Display` (the value's name).
pub trait Named: Copy + PartialEq + Sized + 'static {
    /// What a value of the enumeration is, for messages ("adjacency", "normal source").
    const WHAT: &'static str;
    /// Every value in declaration order, with its name (lower case, words joined by `-`) and
    /// a one-line description.
    const TABLE: &'static [(Self, &'static str, &'static str)];

    /// The value's name. `O(number of values)`.
    fn name(self) -> &'static str {
        Self::TABLE
            .iter()
            .find(|(value, _, _)| *value == self)
            .map_or("?", |(_, name, _)| name)
    }

    /// The value's one-line description.
    fn description(self) -> &'static str {
        Self::TABLE
            .iter()
            .find(|(value, _, _)| *value == self)
            .map_or("", |(_, _, help)| help)
    }

    /// Every name, in declaration order.
    fn names() -> Vec<&'static str> {
        Self::TABLE.iter().map(|(_, name, _)| *name).collect()
    }

    /// The value named `name` (exact, case-sensitive match).
    fn from_name(name: &str) -> Result<Self> {
        Self::TABLE
            .iter()
            .find(|(_, n, _)| *n == name)
            .map(|(value, _, _)| *value)
            .ok_or_else(|| {
                Error::Parse(format!(
                    "unknown {} '{name}' ({})",
                    Self::WHAT,
                    Self::names().join(", ")
                ))
            })
    }
}

/// Implements [`Named`], `FromStr` and `Display` for an enumeration from its name table:
/// `named!(Adjacency, "adjacency", [(Adjacency::Interior, "interior", "…"), …]);`
#[macro_export]
macro_rules! named {
    ($ty:ty, $what:literal, [$(($value:expr, $name:literal, $help:literal)),+ $(,)?]) => {
        impl $crate::names::Named for $ty {
            const WHAT: &'static str = $what;
            const TABLE: &'static [(Self, &'static str, &'static str)] =
                &[$(($value, $name, $help)),+];
        }
        impl ::std::str::FromStr for $ty {
            type Err = $crate::error::Error;
            fn from_str(s: &str) -> $crate::error::Result<Self> {
                <$ty as $crate::names::Named>::from_name(s)
            }
        }
        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str($crate::names::Named::name(*self))
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::Named;
    use crate::image::{ImageFormat, ScalarType};
    use crate::normals::integral_invariant::{BallCentering, IiMethod};
    use crate::operators::{EvaluationMethod, OperatorKind, VertexArea};
    use crate::pipeline::{NormalSource, Positions, Storage};
    use crate::subvoxel::PositionMode;
    use crate::surface::Adjacency;

    /// Every value is in its table once, names are distinct, and each name parses back to it.
    fn round_trips<T: Named + std::fmt::Debug + std::str::FromStr>(all: &[T]) {
        assert_eq!(T::TABLE.len(), all.len(), "{}: table size", T::WHAT);
        let mut names = T::names();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), all.len(), "{}: duplicate names", T::WHAT);
        for &value in all {
            let name = value.name();
            assert!(
                name.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-'),
                "{name}"
            );
            assert!(!value.description().is_empty(), "{name}: no description");
            assert!(T::from_name(name).ok() == Some(value), "{name}");
        }
        let unknown = T::from_name("no-such-name").unwrap_err().to_string();
        assert!(unknown.contains(T::WHAT), "{unknown}");
        assert!(unknown.contains(all[0].name()), "{unknown}");
    }

    #[test]
    fn every_named_enumeration_round_trips_through_its_names() {
        round_trips(&[Adjacency::Interior, Adjacency::Exterior]);
        round_trips(&[BallCentering::InnerOuter, BallCentering::Centroid]);
        round_trips(&[IiMethod::Auto, IiMethod::Exact, IiMethod::Fft]);
        round_trips(&[PositionMode::Centroid, PositionMode::Interpolated]);
        round_trips(&ScalarType::ALL);
        round_trips(&ImageFormat::ALL);
        round_trips(&OperatorKind::ALL);
        round_trips(&[VertexArea::Barycentric, VertexArea::MixedVoronoi]);
        round_trips(&[
            EvaluationMethod::Fast,
            EvaluationMethod::Truncated,
            EvaluationMethod::Exact,
        ]);
        round_trips(&NormalSource::ALL);
        round_trips(&[
            Positions::Auto,
            Positions::Centroid,
            Positions::Interpolated,
        ]);
        round_trips(&[Storage::Auto, Storage::Dense, Storage::Sparse]);
    }

    #[test]
    fn display_is_the_name() {
        assert_eq!(
            OperatorKind::HeatExtrapolated.to_string(),
            "heat-extrapolated"
        );
        assert_eq!(
            "mixed-voronoi".parse::<VertexArea>().unwrap(),
            VertexArea::MixedVoronoi
        );
        assert_eq!(format!("{}", Adjacency::Exterior), "exterior");
    }
}
