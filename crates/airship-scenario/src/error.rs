//! Scenario errors: each names where the problem is.

/// A scenario that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{file}: cannot read: {source}")]
    Io {
        /// The file.
        file: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// Not valid JSON, or a value of the wrong type, or an unknown field.
    #[error("{file}:{line}:{column}: {field}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// Line (1-based).
        line: usize,
        /// Column (1-based).
        column: usize,
        /// Field path where it happened (`.` for the document root).
        field: String,
        /// What serde said.
        message: String,
    },
    /// A value outside its physically possible range.
    #[error("{file}: {field} = {value}: out of range: {allowed}")]
    Invalid {
        /// The file.
        file: String,
        /// Field path, e.g. `plant.semi_minor_axis_m`.
        field: String,
        /// The offending value, as written.
        value: String,
        /// The allowed range.
        allowed: String,
    },
    /// A valid scenario whose world cannot be built (e.g. its plant at its atmosphere).
    #[error("{file}: {what}: {reason}")]
    Unbuildable {
        /// The file.
        file: String,
        /// What could not be built.
        what: &'static str,
        /// Why.
        reason: String,
    },
    /// No built-in scenario of that name.
    #[error("no built-in scenario named '{0}' (run `airship list`)")]
    UnknownBuiltin(String),
}

impl ScenarioError {
    /// An [`ScenarioError::Invalid`] for `file`.
    pub fn invalid(file: &str, field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        ScenarioError::Invalid { file: file.to_string(), field: field.into(), value: shown(value.to_string()), allowed: allowed.into() }
    }
}

/// A value as the error shows it: a number whose positional form is long (`1e-300` is written
/// by `f64`'s `Display` with 300 zeros) in exponent form, the same number; anything else as is.
fn shown(value: String) -> String {
    match value.parse::<f64>() {
        Ok(x) if value.len() > 24 => format!("{x:e}"),
        _ => value,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A long positional number is shown in exponent form and reads back as the same number;
    /// short numbers and text are left as they are.
    #[test]
    fn long_numbers_are_shown_in_exponent_form() {
        let e = ScenarioError::invalid("f.json", "simulation.control_period_s", 1e-300, "> 0");
        let ScenarioError::Invalid { value, .. } = &e else { unreachable!("an Invalid error") };
        assert_eq!((value.as_str(), value.parse::<f64>().unwrap()), ("1e-300", 1e-300));
        let huge = ScenarioError::invalid("f.json", "x", 1.2345e300, "");
        let ScenarioError::Invalid { value, .. } = &huge else { unreachable!("an Invalid error") };
        assert_eq!(value.parse::<f64>().unwrap(), 1.2345e300);
        assert!(value.len() < 16, "{value}");
        for (v, shown) in [(0.001f64.to_string(), "0.001"), ("60".into(), "60"), ("an array of six".into(), "an array of six")] {
            let ScenarioError::Invalid { value, .. } = ScenarioError::invalid("f.json", "x", v, "") else { unreachable!("Invalid") };
            assert_eq!(value, shown);
        }
    }
}
