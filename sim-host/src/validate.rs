//! The one validation vocabulary of the host: a parameter error naming the field path, the
//! value and what was expected, and the checks every configuration uses to produce it.
//!
//! Each crate's error enum wraps [`FieldError`] (e.g. `ConfigError::Invalid`,
//! `AtmosphereError::InvalidParameter`), adding where the value came from (a file, a table);
//! the checks themselves are written only here.

use std::borrow::Cow;
use std::fmt::Display;

/// A parameter outside what it may be: `` `field` = value: expected ... ``.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("`{field}` = {value}: expected {expected}")]
pub struct FieldError {
    /// Dotted path of the parameter as the user writes it, with an index for arrays
    /// (e.g. `controller.kp_att[2]`, `turbulence.length_scale`).
    pub field: String,
    /// The rejected value as written (`{}` formatting: `f64`s round-trip).
    pub value: String,
    /// What a valid value looks like.
    pub expected: Cow<'static, str>,
}

impl FieldError {
    /// The error for `field` holding `value` when `expected` was required.
    pub fn new(
        field: impl Into<String>,
        value: impl Display,
        expected: impl Into<Cow<'static, str>>,
    ) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }

    /// The same error with `prefix.` in front of the field path (a table wrapping a value).
    pub fn within(mut self, prefix: &str) -> Self {
        self.field = format!("{prefix}.{}", self.field);
        self
    }
}

/// True for a finite number > 0.
pub fn is_positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// True for a finite number >= 0.
pub fn is_non_negative(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

/// `Ok(())` when `ok`, else the error for `field` = `value`.
pub fn ensure(
    ok: bool,
    field: &str,
    value: impl Display,
    expected: impl Into<Cow<'static, str>>,
) -> Result<(), FieldError> {
    if ok {
        Ok(())
    } else {
        Err(FieldError::new(field, value, expected))
    }
}

/// A finite number.
pub fn finite(field: &str, v: f64) -> Result<f64, FieldError> {
    ensure(v.is_finite(), field, v, "a finite number").map(|()| v)
}

/// A finite number > 0.
pub fn positive(field: &str, v: f64) -> Result<f64, FieldError> {
    ensure(is_positive(v), field, v, "a finite number > 0").map(|()| v)
}

/// A finite number >= 0.
pub fn non_negative(field: &str, v: f64) -> Result<f64, FieldError> {
    ensure(is_non_negative(v), field, v, "a finite number >= 0").map(|()| v)
}

/// A number in `lo..=hi` (so finite); `expected` says the range in the field's terms.
pub fn in_range(
    field: &str,
    v: f64,
    lo: f64,
    hi: f64,
    expected: &'static str,
) -> Result<f64, FieldError> {
    ensure((lo..=hi).contains(&v), field, v, expected).map(|()| v)
}

/// A count of at least `min`; `expected` says what is counted (e.g. "at least 4 points").
pub fn at_least(
    field: &str,
    v: usize,
    min: usize,
    expected: &'static str,
) -> Result<usize, FieldError> {
    ensure(v >= min, field, v, expected).map(|()| v)
}

/// A list with at least one element (an empty one reads `[]`).
pub fn non_empty<T>(field: &str, items: &[T], expected: &'static str) -> Result<(), FieldError> {
    ensure(!items.is_empty(), field, "[]", expected)
}

/// Applies `check` to every element of an array field, naming the element `field[i]`.
pub fn each(
    field: &str,
    values: &[f64],
    check: impl Fn(&str, f64) -> Result<f64, FieldError>,
) -> Result<(), FieldError> {
    values
        .iter()
        .enumerate()
        .try_for_each(|(i, &v)| check(&format!("{field}[{i}]"), v).map(|_| ()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_field_value_and_expectation() {
        let e = positive("turbulence.length_scale", -1.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`turbulence.length_scale` = -1.5: expected a finite number > 0"
        );
        let e = each("kp_att", &[1.0, 0.5, f64::NAN], non_negative).unwrap_err();
        assert_eq!(e.field, "kp_att[2]");
        assert_eq!(e.value, "NaN");
        assert_eq!(e.within("controller").field, "controller.kp_att[2]");
        assert_eq!(
            at_least("grid.nx", 3, 4, "at least 4 points")
                .unwrap_err()
                .value,
            "3"
        );
    }

    #[test]
    fn accepts_the_boundaries_it_names() {
        assert_eq!(non_negative("x", 0.0), Ok(0.0));
        assert!(positive("x", 0.0).is_err());
        assert!(finite("x", f64::INFINITY).is_err());
        assert_eq!(in_range("x", 1.0, 0.0, 1.0, "in [0, 1]"), Ok(1.0));
        assert!(in_range("x", f64::NAN, 0.0, 1.0, "in [0, 1]").is_err());
        assert_eq!(at_least("n", 4, 4, "at least 4"), Ok(4));
    }
}
