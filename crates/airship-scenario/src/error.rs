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
    /// The file is larger than any scenario (a device or a stream that does not end, or the
    /// wrong file): refused after reading `limit_bytes`.
    #[error("{file}: larger than {limit_bytes} bytes: not a scenario file")]
    TooLarge {
        /// The file.
        file: String,
        /// The most a scenario file may hold.
        limit_bytes: u64,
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
    /// An option of the run (`--threads`, `--samples`, ...) outside its range: not a field of
    /// the scenario's file, so no file is named.
    #[error("{option} = {value}: out of range: {allowed}")]
    BadOption {
        /// The option, as the command line spells it.
        option: &'static str,
        /// The offending value.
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
    /// A [`ScenarioError::BadOption`].
    pub fn bad_option(option: &'static str, value: impl ToString, allowed: impl Into<String>) -> Self {
        ScenarioError::BadOption { option, value: shown(value.to_string()), allowed: shown(allowed.into()) }
    }

    /// An [`ScenarioError::Invalid`] for `file`.
    pub fn invalid(file: &str, field: impl Into<String>, value: impl ToString, allowed: impl Into<String>) -> Self {
        ScenarioError::Invalid {
            file: file.to_string(),
            field: field.into(),
            value: shown(value.to_string()),
            allowed: shown(allowed.into()),
        }
    }
}

/// Text as an error shows it: every number written with more than 24 characters (`f64`'s
/// `Display` writes 1e-300 with 300 zeros, and the numbers of nested errors come that way) in
/// exponent form, the same number (`{:e}` round-trips); everything else as it is.
fn shown(text: String) -> String {
    let bytes = text.as_bytes();
    let is_num = |b: u8| b.is_ascii_digit() || b == b'.';
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < bytes.len() {
        let start = i;
        while i < bytes.len() && is_num(bytes[i]) {
            i += 1;
        }
        if i == start {
            // not a number: one character as it is
            let c = text[i..].chars().next().expect("inside the text");
            out.push(c);
            i += c.len_utf8();
            continue;
        }
        let token = &text[start..i];
        match token.parse::<f64>() {
            Ok(x) if token.len() > 24 => out.push_str(&format!("{x:e}")),
            _ => out.push_str(token),
        }
    }
    out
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
        // numbers inside text (a prior's description, a nested error), signs and all
        let why = format!("std {}, its lowest value = {}, is impossible: t = {} K (> 0)", 1e300, -8.3e306, 2.5e-30);
        let ScenarioError::Invalid { value, allowed, .. } = ScenarioError::invalid("f.json", "x", format!("normal, std {}", 1e300), why)
        else {
            unreachable!("Invalid")
        };
        assert_eq!(value, "normal, std 1e300");
        assert_eq!(allowed, "std 1e300, its lowest value = -8.3e306, is impossible: t = 2.5e-30 K (> 0)");
    }
}
