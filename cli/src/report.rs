//! Helpers of the commands' reports: files, numbers and names as written.

use std::path::Path;
use vitrum::sqp::SqpStatus;

/// An SQP status as `robust.json` and `nominal.json` write it (kebab-case).
pub fn status_name(status: SqpStatus) -> String {
    serde_json::to_value(status)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_else(|| format!("{status:?}"))
}

/// The rows with `-0` written as `0`.
pub fn tidy(rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
    rows.iter()
        .map(|r| r.iter().map(|x| x + 0.0).collect())
        .collect()
}

/// Writes a file; the error names it.
pub fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("cannot write `{}`: {e}", path.display()))
}

/// Display name of a measure: `sigma_x` → `σx`.
pub fn pretty(name: &str) -> String {
    match name.strip_prefix("sigma_") {
        Some(rest) => format!("σ{rest}"),
        None => name.to_owned(),
    }
}

/// A number with at most 4 significant digits, without trailing zeros.
pub fn short(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
    let text = format!("{x:.digits$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_owned()
    } else {
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_numbers() {
        assert_eq!(short(45000.0), "45000");
        assert_eq!(short(45.0), "45");
        assert_eq!(short(31.63812), "31.64");
        assert_eq!(short(0.0123456), "0.01235");
    }
}
