//! The heights of a climb as a typed range: lengths in metres or in wheel radii, resolved
//! against a rover's largest wheel, checked and bounded in one place ([`MAX_HEIGHTS`]). The
//! text form `H0:H1:DH` (`0.5r:4r:0.5r`) is parsed here so that the command line and Python
//! read it the same way.

use crate::CapabilityError;
use std::str::FromStr;

/// Largest number of heights of one climb.
pub const MAX_HEIGHTS: usize = 200;

/// A length: metres, or a multiple of the rover's largest wheel radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Length {
    /// Metres.
    Metres(f64),
    /// Wheel radii (`1.5r`).
    Radii(f64),
}

impl Length {
    /// The length in metres for wheels of `radius` metres.
    pub fn metres(self, radius: f64) -> f64 {
        match self {
            Length::Metres(m) => m,
            Length::Radii(k) => k * radius,
        }
    }
}

impl FromStr for Length {
    type Err = CapabilityError;

    /// Metres (`0.05`) or wheel radii (`1.5r`); a finite number.
    fn from_str(text: &str) -> Result<Length, CapabilityError> {
        let t = text.trim();
        let (number, radii) = match t.strip_suffix('r') {
            Some(n) => (n.trim(), true),
            None => (t, false),
        };
        let not_a_length = || CapabilityError::NotALength {
            text: crate::excerpt(t),
        };
        let v: f64 = number.parse().map_err(|_| not_a_length())?;
        if !v.is_finite() {
            return Err(not_a_length());
        }
        Ok(if radii {
            Length::Radii(v)
        } else {
            Length::Metres(v)
        })
    }
}

/// The heights a climb tries.
#[derive(Debug, Clone, PartialEq)]
pub enum Heights {
    /// These heights, metres, increasing.
    List(Vec<f64>),
    /// From `from` to `to` (both included) every `step`.
    Range {
        /// The lowest height.
        from: Length,
        /// The highest height.
        to: Length,
        /// The distance between heights.
        step: Length,
    },
}

impl From<Vec<f64>> for Heights {
    fn from(heights: Vec<f64>) -> Heights {
        Heights::List(heights)
    }
}

impl Heights {
    /// From `from` to `to` (both included) every `step`.
    pub fn range(from: Length, to: Length, step: Length) -> Heights {
        Heights::Range { from, to, step }
    }

    /// The heights in metres for a rover whose largest wheel radius is `radius`: positive,
    /// finite, increasing and at most [`MAX_HEIGHTS`]; an error names what is not.
    ///
    /// ```
    /// use quasistatic_capability::{Heights, Length};
    /// let h: Heights = "0.5r:1.5r:0.5r".parse()?;
    /// assert_eq!(h.resolve(0.1)?, vec![0.05, 0.1, 0.15]);
    /// let reversed = Heights::range(Length::Metres(0.2), Length::Metres(0.1), Length::Metres(0.1));
    /// assert!(reversed.resolve(0.1).is_err());
    /// # Ok::<(), quasistatic_capability::CapabilityError>(())
    /// ```
    pub fn resolve(&self, radius: f64) -> Result<Vec<f64>, CapabilityError> {
        let heights = match self {
            Heights::List(h) => h.clone(),
            Heights::Range { from, to, step } => {
                let (a, b, d) = (from.metres(radius), to.metres(radius), step.metres(radius));
                if b < a {
                    return Err(CapabilityError::HeightsReversed { from: a, to: b });
                }
                steps(a, b, d, "heights", MAX_HEIGHTS)?
            }
        };
        if heights.is_empty() {
            return Err(CapabilityError::NoHeights);
        }
        if heights.len() > MAX_HEIGHTS {
            return Err(CapabilityError::TooMany {
                what: "heights",
                count: heights.len() as f64,
                max: MAX_HEIGHTS,
            });
        }
        if let Some(&h) = heights.iter().find(|h| !h.is_finite() || **h <= 0.0) {
            return Err(out_of_range("height", h));
        }
        if heights.windows(2).any(|w| !(w[1] > w[0])) {
            return Err(CapabilityError::HeightsNotIncreasing);
        }
        Ok(heights)
    }
}

impl FromStr for Heights {
    type Err = CapabilityError;

    /// `H0:H1:DH`, both ends included, each a number of metres or of wheel radii (`1.5r`).
    fn from_str(text: &str) -> Result<Heights, CapabilityError> {
        let parts: Vec<&str> = text.split(':').collect();
        let [a, b, d] = parts.as_slice() else {
            return Err(CapabilityError::NotARange {
                text: crate::excerpt(text),
            });
        };
        Ok(Heights::range(a.parse()?, b.parse()?, d.parse()?))
    }
}

fn out_of_range(what: &'static str, value: f64) -> CapabilityError {
    CapabilityError::OutOfRange {
        what,
        value,
        expected: "a positive number",
    }
}

/// The values from `a` to `b` every `d`, both ends included (`b` within a billionth of a
/// step), each without the rounding noise of `a + d*i`; an error for a step that is not
/// positive, a reversed range or more than `max` values (`what` names them).
///
/// ```
/// let v = quasistatic_capability::steps(0.1, 0.3, 0.1, "values", 10)?;
/// assert_eq!(v, vec![0.1, 0.2, 0.3]);
/// // Tiny spans keep their upper end.
/// assert_eq!(quasistatic_capability::steps(1e-13, 3e-13, 1e-13, "values", 10)?.len(), 3);
/// # Ok::<(), quasistatic_capability::CapabilityError>(())
/// ```
pub fn steps(
    a: f64,
    b: f64,
    d: f64,
    what: &'static str,
    max: usize,
) -> Result<Vec<f64>, CapabilityError> {
    for v in [a, b, d] {
        if !v.is_finite() {
            return Err(CapabilityError::OutOfRange {
                what: "range bound",
                value: v,
                expected: "finite",
            });
        }
    }
    if !(d > 0.0) {
        return Err(out_of_range("step", d));
    }
    if b < a {
        return Err(CapabilityError::OutOfRange {
            what: "range end",
            value: b,
            expected: "at or above the range's start",
        });
    }
    let n = ((b - a) / d + 1e-9).floor() + 1.0;
    if !(n <= max as f64) {
        return Err(CapabilityError::TooMany {
            what,
            count: n,
            max,
        });
    }
    Ok((0..n as usize).map(|i| tidy(a + d * i as f64, d)).collect())
}

/// `x` on a grid of step `d` without the rounding noise of `a + d*i`: zero within a
/// billionth of a step, else twelve significant digits.
fn tidy(x: f64, d: f64) -> f64 {
    if x.abs() < 1e-9 * d {
        return 0.0;
    }
    format!("{x:.11e}").parse().unwrap_or(x)
}

#[cfg(test)]
#[allow(clippy::expect_used)]
mod tests {
    use super::*;

    #[test]
    fn radii_resolve_against_the_wheel_radius_and_bad_ranges_are_named() {
        let h: Heights = "1r:2r:1r".parse().expect("a range");
        assert_eq!(h.resolve(0.25).expect("two heights"), vec![0.25, 0.5]);
        assert!(matches!(
            "0.1:0.2".parse::<Heights>(),
            Err(CapabilityError::NotARange { .. })
        ));
        assert!(matches!(
            "0.1:x:0.1".parse::<Heights>(),
            Err(CapabilityError::NotALength { .. })
        ));
        assert!(matches!(
            "0.1:inf:0.1".parse::<Heights>(),
            Err(CapabilityError::NotALength { .. })
        ));
        let too_many: Heights = "1e-6:1:1e-6".parse().expect("a range");
        assert!(matches!(
            too_many.resolve(0.1),
            Err(CapabilityError::TooMany { .. })
        ));
        assert!(matches!(
            "0:0.1:0.1"
                .parse::<Heights>()
                .expect("a range")
                .resolve(0.1),
            Err(CapabilityError::OutOfRange { .. })
        ));
        assert!(matches!(
            Heights::List(vec![0.2, 0.1]).resolve(0.1),
            Err(CapabilityError::HeightsNotIncreasing)
        ));
    }
}
