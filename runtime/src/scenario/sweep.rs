//! Sweeps: a scenario's values varied over a grid, one scenario per point.
//!
//! A sweep file mirrors a scenario and gives each key it varies the list of
//! its values; any key of the scenario format can be swept, by its key path:
//!
//! ```toml
//! [parameters]
//! tau = [40e3, 45e3]      # Pa
//! rho = [2500.0, 3000.0]  # the plate's density, so its mass
//! [robust]
//! disturbance = [[0.04, 0.04, 0.04], [0.0625, 0.0625, 0.0625]]  # Q_w
//! ```
//!
//! Its points are the cartesian product of the lists, in the order the keys
//! are written, the last varying fastest (here 8 points, the first with
//! τ = 40e3, ρ = 2500, Q_w = 0.04 I). Point p is the scenario with each swept
//! key set to its value there; its errors at a swept key are placed at that
//! value in the sweep file.

use super::diagnostic::{Diagnostic, ScenarioError};
use super::key_path::{below, leaf, other_name, parse_diagnostic, span_of};
use super::schema::RENAMED_KEYS;
use super::{Origin, Scenario};
use toml::de::DeTable;
use toml::{Table, Value};

/// A parsed sweep file.
#[derive(Clone, Debug)]
pub struct Sweep {
    origin: Origin,
    /// The swept key paths and their values, in the file's order.
    keys: Vec<(String, Vec<Value>)>,
}

impl Sweep {
    /// Parses a sweep; `path` is only used in error messages. Every value
    /// must be a non-empty list, and the sweep must vary something.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Sweep, ScenarioError> {
        let origin = Origin {
            path: path.to_owned(),
            text: text.to_owned(),
        };
        let table: Table = toml::from_str(text)
            .map_err(|e| ScenarioError::Parse(Box::new(parse_diagnostic(&e, &origin))))?;
        let mut keys = Vec::new();
        let mut errors = Vec::new();
        leaves(&table, "", &mut keys, &mut |field, message| {
            errors.push(origin.error(field, message));
        });
        let varied = |key: &str| keys.iter().any(|(field, _)| field == key);
        for (name, old) in RENAMED_KEYS {
            if varied(name) && varied(old) {
                let message = format!(
                    "the old name of `{name}`, which the sweep varies too: vary one of them"
                );
                errors.push(origin.error(old, message));
            }
        }
        if keys.is_empty() && errors.is_empty() {
            errors.push(Diagnostic::new(
                Some(&origin),
                String::new(),
                "the sweep varies nothing: give a key of the scenario a list of values, as `[parameters]` `tau = [40e3, 45e3]`".into(),
                None,
            ));
        }
        if keys
            .iter()
            .try_fold(1usize, |n, (_, v)| n.checked_mul(v.len()))
            .is_none()
        {
            errors.push(Diagnostic::new(
                Some(&origin),
                String::new(),
                "the sweep has more points than can be counted".into(),
                None,
            ));
        }
        if !errors.is_empty() {
            return Err(ScenarioError::Invalid(errors));
        }
        let spans = DeTable::parse(text).map(|t| t.into_inner()).ok();
        let position = |field: &str| spans.as_ref().and_then(|t| span_of(t, field, true));
        keys.sort_by_key(|(field, _)| position(field).map_or(0, |s| s.start));
        Ok(Sweep { origin, keys })
    }

    /// The file as given.
    pub fn path(&self) -> &str {
        &self.origin.path
    }

    /// The file's text.
    pub fn text(&self) -> &str {
        &self.origin.text
    }

    /// The number of points.
    pub fn points(&self) -> usize {
        self.keys.iter().map(|(_, v)| v.len()).product()
    }

    /// The key paths and their values at point `p` (< [`Sweep::points`]).
    pub fn point(&self, p: usize) -> Vec<(&str, &Value)> {
        (self.keys.iter().zip(self.indices(p)))
            .map(|((field, values), i)| (field.as_str(), &values[i]))
            .collect()
    }

    /// The index of each key's value at point `p`, the last key fastest.
    fn indices(&self, mut p: usize) -> Vec<usize> {
        let mut indices = vec![0; self.keys.len()];
        for (i, (_, values)) in self.keys.iter().enumerate().rev() {
            indices[i] = p % values.len();
            p /= values.len();
        }
        indices
    }

    /// `base` at point `p`, parsed; it is named by the base's path and the
    /// point's values in its errors, and its errors at swept keys are
    /// placed in the sweep file.
    pub fn scenario(&self, base: &Scenario, p: usize) -> Result<Scenario, ScenarioError> {
        let base_path = base.source_path().unwrap_or("<scenario>");
        let base_text = base.source_text().unwrap_or("");
        let mut table: Table = toml::from_str(base_text).map_err(|e| {
            ScenarioError::Parse(Box::new(Diagnostic::new(
                None,
                String::new(),
                format!("the sweep needs the scenario's text: {e}"),
                None,
            )))
        })?;
        let point = self.point(p);
        for (field, value) in &point {
            set(&mut table, field, (*value).clone()).map_err(|parent| {
                let message = format!("`{parent}` is not a table in {base_path}");
                ScenarioError::Invalid(vec![self.origin.error(field, message)])
            })?;
        }
        let values: Vec<String> = point.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        let name = format!("{base_path} at sweep point {p} ({})", values.join(", "));
        let text = toml::to_string(&table).map_err(|e| {
            ScenarioError::Invalid(vec![Diagnostic::new(
                None,
                name.clone(),
                e.to_string(),
                None,
            )])
        })?;
        Scenario::from_toml_str(&text, &name).map_err(|e| self.locate(p, e))
    }

    /// `error` of the scenario at point `p` with each problem at a swept key
    /// placed at that key's value in the sweep file (`parameters.tau[1]`);
    /// the others are left as they are.
    pub fn locate(&self, p: usize, error: ScenarioError) -> ScenarioError {
        let indices = self.indices(p);
        let place = |d: &Diagnostic| {
            let swept = self.keys.iter().zip(&indices).find_map(|((key, _), i)| {
                below(&d.field, key).map(|rest| format!("{key}[{i}]{rest}"))
            });
            swept.map_or_else(
                || d.clone(),
                |field| self.origin.error(&field, d.message.clone()),
            )
        };
        match error {
            ScenarioError::Parse(d) => ScenarioError::Parse(Box::new(place(&d))),
            ScenarioError::Invalid(ds) => ScenarioError::Invalid(ds.iter().map(place).collect()),
            read @ ScenarioError::Read { .. } => read,
        }
    }
}

impl Origin {
    /// An error at the value of the key path `field` in this file.
    fn error(&self, field: &str, message: String) -> Diagnostic {
        let span = DeTable::parse(&self.text)
            .ok()
            .and_then(|t| span_of(t.get_ref(), field, false));
        Diagnostic::new(Some(self), field.to_owned(), message, span)
    }
}

/// Collects the lists of `table` under the key path `prefix` into `keys`;
/// `error` gets the values that are not non-empty lists.
fn leaves(
    table: &Table,
    prefix: &str,
    keys: &mut Vec<(String, Vec<Value>)>,
    error: &mut impl FnMut(&str, String),
) {
    for (key, value) in table {
        let field = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            Value::Table(t) => leaves(t, &field, keys, error),
            Value::Array(values) if values.is_empty() => error(
                &field,
                "an empty list: a swept key needs at least one value".into(),
            ),
            Value::Array(values) => keys.push((field, values.clone())),
            other => error(
                &field,
                format!("a sweep lists the values of a key, as `[{other}]`; got one value"),
            ),
        }
    }
}

/// Sets the key path `field` of `table` (its tables made if missing, the
/// other name of a renamed key removed); the key path of a parent that is
/// not a table if there is one.
fn set(table: &mut Table, field: &str, value: Value) -> Result<(), String> {
    let mut table = table;
    let mut parts = field.split('.').peekable();
    let mut walked = String::new();
    while let Some(part) = parts.next() {
        if !walked.is_empty() {
            walked.push('.');
        }
        walked.push_str(part);
        if parts.peek().is_none() {
            if let Some(other) = other_name(&walked) {
                table.remove(leaf(other));
            }
            table.insert(part.to_owned(), value);
            return Ok(());
        }
        let entry = table
            .entry(part.to_owned())
            .or_insert_with(|| Value::Table(Table::new()));
        table = match entry {
            Value::Table(t) => t,
            _ => return Err(walked),
        };
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const SWEEP: &str =
        "[parameters]\ntau = [40e3, 45e3]\n\n[transcription]\nintervals = [4, 5, \"small\"]\n";

    fn base() -> Scenario {
        Scenario::from_toml_str(crate::scenario::tests::MINIMAL, "s.toml").unwrap()
    }

    #[test]
    fn points_are_the_product_in_the_files_order() {
        // Written out of the (sorted) order of the keys: the file's order counts.
        let text =
            "[transcription]\nintervals = [4, 5]\n[bounds]\ntime = [[0.1, 2.0], [0.1, 3.0]]\n";
        let sweep = Sweep::from_toml_str(text, "sweep.toml").unwrap();
        assert_eq!(sweep.points(), 4);
        let point = |p| -> Vec<String> {
            (sweep.point(p).iter())
                .map(|(k, v)| format!("{k} = {v}"))
                .collect()
        };
        assert_eq!(
            point(1),
            ["transcription.intervals = 4", "bounds.time = [0.1, 3.0]"]
        );
        assert_eq!(
            point(2),
            ["transcription.intervals = 5", "bounds.time = [0.1, 2.0]"]
        );
        let s = sweep.scenario(&base(), 3).unwrap();
        assert_eq!((s.transcription.intervals, s.bounds.time), (5, (0.1, 3.0)));
        assert_eq!(
            s.source_path(),
            Some("s.toml at sweep point 3 (transcription.intervals = 5, bounds.time = [0.1, 3.0])")
        );
        // The rest of the scenario is kept.
        assert_eq!(s.target.theta, base().target.theta);
    }

    #[test]
    fn swept_keys_missing_from_the_scenario_are_added() {
        let sweep = Sweep::from_toml_str("parameters.m1 = [1.0, 2.0]", "sweep.toml").unwrap();
        let s = sweep.scenario(&base(), 1).unwrap();
        assert_eq!(s.parameters.get("m1"), Some(&2.0));
    }

    #[test]
    fn bad_sweeps_are_placed_in_the_sweep_file() {
        let err = |text: &str| -> Vec<String> {
            let e = Sweep::from_toml_str(text, "sweep.toml").unwrap_err();
            e.diagnostics().iter().map(Diagnostic::to_string).collect()
        };
        assert_eq!(
            err("[parameters]\ntau = 45e3\n"),
            [
                "sweep.toml:2:7: error: parameters.tau: a sweep lists the values of a key, as `[45000.0]`; got one value\n  |\n2 | tau = 45e3\n  |       ^^^^"
            ]
        );
        let empty = err("[parameters]\ntau = []\n");
        assert!(
            empty[0].starts_with("sweep.toml:2:7: error: parameters.tau: an empty list"),
            "{empty:?}"
        );
        assert!(err("")[0].starts_with("sweep.toml: error: the sweep varies nothing"));
        assert!(err("tau = [1,")[0].starts_with("sweep.toml:1:"));
    }

    #[test]
    fn a_points_errors_at_swept_keys_point_at_their_value() {
        let sweep = Sweep::from_toml_str(SWEEP, "sweep.toml").unwrap();
        // Point 5: tau = 45e3, intervals = "small" — a type error of the scenario.
        let e = sweep.scenario(&base(), 5).unwrap_err();
        let d = &e.diagnostics()[0];
        assert_eq!(
            (d.path.as_str(), d.field.as_str(), d.location),
            ("sweep.toml", "transcription.intervals[2]", Some((5, 20)))
        );
        // A key the scenario format does not know.
        let sweep = Sweep::from_toml_str("[bounds]\ntimes = [[0.1, 2.0]]\n", "sweep.toml").unwrap();
        let d = &sweep.scenario(&base(), 0).unwrap_err().diagnostics()[0].clone();
        assert_eq!(
            (d.field.as_str(), d.location),
            ("bounds.times[0]", Some((2, 10)))
        );
        assert!(d.message.starts_with("unknown field `times`"), "{d}");
        // A swept table under a value that is not one.
        let sweep = Sweep::from_toml_str("model.name = [\"x\"]", "sweep.toml").unwrap();
        let e = sweep.scenario(&base(), 0).unwrap_err().to_string();
        assert!(
            e.starts_with("sweep.toml:1:14: error: model.name: `model` is not a table in s.toml"),
            "{e}"
        );
    }

    #[test]
    fn errors_found_when_resolving_a_point_are_located_too() {
        let sweep = Sweep::from_toml_str(SWEEP, "sweep.toml").unwrap();
        let s = sweep.scenario(&base(), 0).unwrap();
        let e = s.error_at("parameters.tau", "no such parameter");
        let located = sweep.locate(0, ScenarioError::Invalid(vec![e]));
        assert_eq!(
            located.to_string(),
            "sweep.toml:2:8: error: parameters.tau[0]: no such parameter\n  |\n2 | tau = [40e3, 45e3]\n  |        ^^^^"
        );
        let elsewhere = s.error_at("bounds.theta[1]", "empty bound");
        let kept = sweep.locate(0, ScenarioError::Invalid(vec![elsewhere.clone()]));
        assert_eq!(kept.diagnostics(), [elsewhere]);
    }

    #[test]
    fn a_renamed_key_is_swept_under_either_name() {
        let base = |key: &str| {
            let text = format!(
                "{}[transcription]\n{key} = 10\n",
                crate::scenario::tests::MINIMAL
            );
            Scenario::from_toml_str(&text, "s.toml").unwrap()
        };
        // The base writes one name, the sweep the other.
        for (written, swept) in [("intervals", "pieces"), ("pieces", "intervals")] {
            let text = format!("[transcription]\n{swept} = [4, 0]\n");
            let sweep = Sweep::from_toml_str(&text, "sweep.toml").unwrap();
            let s = sweep.scenario(&base(written), 1).unwrap();
            assert_eq!(s.transcription.intervals, 0);
            // A problem found at the key is placed at the sweep's value.
            let e = s.error_at("transcription.intervals", "needs at least 1 interval");
            let located = sweep.locate(1, ScenarioError::Invalid(vec![e]));
            let d = &located.diagnostics()[0];
            let field = format!("transcription.{swept}[1]");
            assert_eq!(
                (d.path.as_str(), d.field.as_str(), d.location),
                ("sweep.toml", field.as_str(), Some((2, swept.len() + 8)))
            );
        }
        let both = "[transcription]\nintervals = [4]\npieces = [5]\n";
        assert_eq!(
            Sweep::from_toml_str(both, "sweep.toml")
                .unwrap_err()
                .to_string(),
            "sweep.toml:3:10: error: transcription.pieces: the old name of `transcription.intervals`, which the sweep varies too: vary one of them\n  |\n3 | pieces = [5]\n  |          ^^^"
        );
    }
}
