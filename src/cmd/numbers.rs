//! The positive numbers flags take (clap value parsers), one rule and one
//! message for all: finite and > 0, else `"X" is not a positive number[ of UNIT]`.

fn positive_of(text: &str, unit: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() && v > 0.0 => Ok(v),
        _ => Err(format!("{text:?} is not a positive number{unit}")),
    }
}

/// A positive number with no unit named (a rate factor, a cut-off).
pub fn positive(text: &str) -> Result<f64, String> {
    positive_of(text, "")
}

/// A positive number of seconds.
pub fn seconds(text: &str) -> Result<f64, String> {
    positive_of(text, " of seconds")
}

/// A positive number of Hz.
pub fn hz(text: &str) -> Result<f64, String> {
    positive_of(text, " of Hz")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_finite_numbers_above_zero_pass_and_the_message_names_the_unit() {
        assert_eq!(seconds("2.5"), Ok(2.5));
        for bad in ["0", "-1", "nan", "inf", "x", ""] {
            assert!(positive(bad).is_err(), "{bad}");
        }
        assert_eq!(hz("0").unwrap_err(), "\"0\" is not a positive number of Hz");
        assert_eq!(seconds("x").unwrap_err(), "\"x\" is not a positive number of seconds");
        assert_eq!(positive("-1").unwrap_err(), "\"-1\" is not a positive number");
    }
}
