//! Typed errors of the catenary maths, and [`Compact`], the number format of
//! their messages.

use std::fmt;

/// Why a catenary could not be computed. Never a panic, never a NaN.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CatenaryError {
    /// An input was NaN or infinite.
    #[error("{field} is not finite")]
    NonFinite { field: &'static str },
    /// Cable length ≤ 0.
    #[error("cable length must be positive, got {} m", Compact(*.length))]
    NonPositiveLength { length: f64 },
    /// Half-span (of a setpoint, or given to the solver) ≤ 0.
    #[error("half-span must be positive, got {} m", Compact(*.half_span))]
    NonPositiveSpan { half_span: f64 },
    /// The two ends at the same horizontal position, one above the other: a
    /// vertical cable, which has no catenary shape.
    #[error("the ends are vertically aligned (no horizontal span): a vertical cable has no catenary shape")]
    VerticalEnds,
    /// Cable mass < 0.
    #[error("cable mass must not be negative, got {} kg", Compact(*.mass))]
    NegativeMass { mass: f64 },
    /// The ends are at least a cable length apart: taut or impossible.
    #[error("the ends are {} m apart, at or beyond the cable length {} m", Compact(*.distance), Compact(*.length))]
    Taut { distance: f64, length: f64 },
    /// A cable so much longer than its span that its shape overflows double
    /// precision (ℓ/span beyond about 10³⁰⁵).
    #[error("a cable of {} m over a span of {} m is beyond double precision: its shape overflows", Compact(*.length), Compact(*.span))]
    TooLong { length: f64, span: f64 },
    /// A standard deviation (of an end's axis or of the length) < 0.
    #[error("{field} must not be negative, got {} m", Compact(*.sigma))]
    NegativeSigma { field: &'static str, sigma: f64 },
    /// Load mass < 0.
    #[error("load mass must not be negative, got {} kg", Compact(*.mass))]
    NegativeLoad { mass: f64 },
    /// A fixed hook's arc length from A outside (0, ℓ).
    #[error("the hook must be on the cable, at an arc length in (0, {}) m from A, got {} m", Compact(*.length), Compact(*.arc_length))]
    HookOffCable { arc_length: f64, length: f64 },
    /// A load on a cable of zero mass: two straight segments, not a catenary.
    #[error("a load of {} kg on a massless cable has no catenary shape", Compact(*.load_mass))]
    MasslessCable { load_mass: f64 },
    /// The loaded solver spent its budget of residual evaluations.
    #[error("the loaded catenary did not converge within {iterations} evaluations")]
    NoConvergence { iterations: u32 },
}

/// A number for a message or a table: Rust's shortest round-trip digits, in
/// scientific notation when `|x| ≥ 10¹⁶` or `0 < |x| < 10⁻⁴` (Python's
/// `repr` rule), so that `1e308` is not printed as 309 digits. With a
/// precision (`{:.3}`) the digits after the point are fixed, and only
/// `|x| ≥ 10¹⁶` turns scientific (small numbers round to zero as usual).
/// NaN and infinities print as Rust prints them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compact(pub f64);

impl fmt::Display for Compact {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let magnitude = x.abs();
        let huge = magnitude.is_finite() && magnitude >= 1e16;
        let tiny = magnitude > 0.0 && magnitude < 1e-4;
        match f.precision() {
            Some(p) if huge => write!(f, "{x:.p$e}"),
            Some(p) => write!(f, "{x:.p$}"),
            None if huge || tiny => write!(f, "{x:e}"),
            None => write!(f, "{x}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_numbers_switch_to_scientific_outside_the_plain_range() {
        let plain = |x: f64| format!("{}", Compact(x));
        assert_eq!(plain(1e308), "1e308");
        assert_eq!(plain(-2.5e16), "-2.5e16");
        assert_eq!(plain(1e-320), "1e-320");
        assert_eq!(plain(3e-5), "3e-5");
        // The plain range is Rust's shortest round-trip text.
        assert_eq!(plain(0.1 + 0.2), "0.30000000000000004");
        assert_eq!(plain(9_999_999_999_999_998.0), "9999999999999998");
        assert_eq!(plain(1e-4), "0.0001");
        assert_eq!((plain(0.0), plain(-0.0), plain(2.0)), ("0".into(), "-0".into(), "2".into()));
        assert_eq!((plain(f64::NAN), plain(f64::NEG_INFINITY)), ("NaN".into(), "-inf".into()));
        // Every form reads back to the same double.
        for x in [1e308, 3e-5, 1.234_567_890_123_e20, f64::MIN_POSITIVE, 5e-324] {
            assert_eq!(plain(x).parse::<f64>().unwrap(), x, "{x:e}");
        }
        // With a precision: fixed digits, scientific only when huge.
        assert_eq!(format!("{:.3}", Compact(1.23456)), "1.235");
        assert_eq!(format!("{:.3}", Compact(1e-7)), "0.000");
        assert_eq!(format!("{:.3}", Compact(4.99e149)), "4.990e149");
    }

    #[test]
    fn messages_stay_short_for_extreme_values() {
        let e = CatenaryError::Taut { distance: 0.8246211251235321, length: 1e308 };
        assert_eq!(e.to_string(), "the ends are 0.8246211251235321 m apart, at or beyond the cable length 1e308 m");
        let e = CatenaryError::NonPositiveLength { length: -1e300 };
        assert_eq!(e.to_string(), "cable length must be positive, got -1e300 m");
    }
}
