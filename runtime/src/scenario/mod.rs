//! Scenario files: a problem instance in TOML, read at run time.
//!
//! A scenario names a built-in model (or is solved on a spec's, read at run
//! time), overrides some of its parameters and
//! states the nominal time-optimal OCP (docs/problems.md): the boundary states,
//! the bounds and the transcription. [`Scenario::from_toml_str`] and
//! [`Scenario::load`] parse it (every table denies unknown keys, so a typo is
//! an error, not a silently ignored line); [`Scenario::resolve`] applies it to
//! a model and checks it against the model, giving the
//! [`OcpSpec`](crate::ocp::OcpSpec) the solver consumes. A [`Sweep`] varies
//! some of its keys over a grid of values, one scenario per point.
//!
//! ```toml
//! model = "youbot-glass"             # the CLI name of a built-in model (optional
//!                                    # when the spec is given: `vitrum nominal --spec`)
//! description = "…"                  # optional
//!
//! [initial]                          # s(0) = (θ, θ̇, u), NQ entries each (explicit
//!                                    # dynamics: theta = x, no theta_dot, u)
//! theta = [0.0, 0.0, 0.5]
//! theta_dot = [0.0, 0.0, 0.0]        # optional, default 0
//! u = "gravity-holding"              # u = −h(θ, 0), or a list like theta
//!
//! [target]                           # s(T), the same keys; an entry "free"
//! theta = [1.5707963267948966, 0.0, 1.5707963267948966]
//! theta_dot = ["free", "free", 0.0]  # leaves it to the solver, within bounds
//! u = "gravity-holding"
//!
//! [bounds]                           # one [lo, hi] per coordinate; ±inf allowed
//! theta = [[-2.95, 2.95], [-1.13, 1.57], [-2.88, 2.88]]
//! theta_dot = [[-5.0, 5.0], [-5.0, 5.0], [-5.0, 5.0]]   # optional, default unbounded
//! u = [[-10.0, 10.0], [-10.0, 10.0], [-1.0, 1.0]]
//! v = [[-20.0, 20.0], [-20.0, 20.0], [-20.0, 20.0]]
//! time = [0.05, 10.0]                # optional, this default
//!
//! [transcription]                    # optional, these defaults
//! intervals = 10                     # N control intervals, v constant on each
//! integrator = "rk4"
//! steps_per_interval = 10
//! path_constraints = "nodes"         # nodes | steps (also after every RK4 step) | off
//! initial_time = 1.0                 # guess of T; default 1 s clamped into `time`
//! starts = [0.8, 1.5, 2.0]           # optional: the guesses of T of a multi-start
//!
//! [parameters]                       # optional: spec parameters by name
//! tau = 45e3
//!
//! [mpc]                              # optional, this default
//! replan_every = 1                   # re-plan every this many intervals of the plan
//! soft_penalty = 100                 # ρ of the nominal MPC's soft rows; 0: hard rows
//! ```
//!
//! The `[robust]` table (the disturbance set, the terminal ellipsoid and
//! the robust scheme's choices) is described in [`RobustTable`].
//!
//! Errors name the file, line and column, the field as a key path
//! (`bounds.theta[1]`) and show the line with a caret under the offending
//! text:
//!
//! ```text
//! youbot_glass.toml:21:25: error: bounds.theta[1]: empty bound: lo = 1.57 > hi = -1.13
//!    |
//! 21 | theta = [[-2.95, 2.95], [1.57, -1.13], [-2.88, 2.88]]  # rad
//!    |                         ^^^^^^^^^^^^^
//! ```
//!
//! A table or key the format does not know is an error. The old names
//! `pieces` and `steps_per_piece` of `[transcription]` `intervals` and
//! `steps_per_interval` are still accepted, with the same meaning (a file
//! that gives a key under both names is an error).
//!
//! ```
//! use vitrum::scenario::Scenario;
//! let scenario = Scenario::from_toml_str(vitrum_models::YOUBOT_GLASS_SCENARIO, "youbot_glass.toml")?;
//! let mut model = vitrum_models::YoubotGlass::default();
//! let ocp = scenario.resolve(&mut model)?;
//! assert_eq!((ocp.intervals, ocp.steps_per_interval), (10, 10));
//! let u2 = ocp.initial[7].unwrap(); // the gravity-holding u₂(0)
//! assert!((u2 - 4.699).abs() < 1e-3);
//! # Ok::<(), vitrum::scenario::ScenarioError>(())
//! ```

mod diagnostic;
mod key_path;
mod robust;
mod schema;
mod sweep;
mod validate;
mod visitors;

pub use diagnostic::{Diagnostic, ScenarioError};
pub use robust::{BounderName, Matrix, RobustTable};
pub use schema::{BoundaryState, Bounds, Integrator, MpcTable, Scenario, Torque, Transcription};
pub use sweep::Sweep;

use key_path::parse_diagnostic;
use std::fmt;
use std::path::Path;

/// Where a scenario came from (kept to place the errors of `resolve`).
#[derive(Clone)]
struct Origin {
    path: String,
    text: String,
}

impl fmt::Debug for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Origin")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

impl Scenario {
    /// Parses a scenario; `path` is only used in error messages.
    pub fn from_toml_str(text: &str, path: &str) -> Result<Scenario, ScenarioError> {
        let origin = Origin {
            path: path.to_owned(),
            text: text.to_owned(),
        };
        match toml::from_str::<Scenario>(text) {
            Ok(mut scenario) => {
                scenario.origin = Some(origin);
                Ok(scenario)
            }
            Err(e) => Err(ScenarioError::Parse(Box::new(parse_diagnostic(
                &e, &origin,
            )))),
        }
    }

    /// Reads and parses a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Scenario, ScenarioError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// The path given when the scenario was parsed.
    pub fn source_path(&self) -> Option<&str> {
        self.origin.as_ref().map(|o| o.path.as_str())
    }

    /// The text it was parsed from.
    pub fn source_text(&self) -> Option<&str> {
        self.origin.as_ref().map(|o| o.text.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    pub(super) const MINIMAL: &str = r#"
model = "two-link"

[initial]
theta = [0.0, 0.0]
u = "gravity-holding"

[target]
theta = [1.0, 0.0]
theta_dot = [0, "free"]
u = [0.0, 1.5]

[bounds]
theta = [[-3.0, 3.0], [-3.0, 3.0]]
u = [[-10.0, 10.0], [-10.0, 10.0]]
v = [[-20.0, 20.0], [-20.0, 20.0]]
"#;

    fn parse_err(text: &str) -> Diagnostic {
        match Scenario::from_toml_str(text, "s.toml") {
            Err(ScenarioError::Parse(d)) => *d,
            other => panic!("expected a parse error, got {other:?}"),
        }
    }

    #[test]
    fn minimal_scenario_takes_the_defaults() {
        let s = Scenario::from_toml_str(MINIMAL, "s.toml").unwrap();
        assert_eq!(s.model.as_deref(), Some("two-link"));
        assert_eq!(s.initial.u, Torque::GravityHolding);
        assert_eq!(s.initial.theta_dot, None);
        assert_eq!(s.target.u, Torque::Values(vec![Some(0.0), Some(1.5)]));
        assert_eq!(s.target.theta_dot, Some(vec![Some(0.0), None]));
        assert_eq!(s.bounds.theta_dot, None);
        assert_eq!(s.bounds.time, (0.05, 10.0));
        assert_eq!(s.transcription, Transcription::default());
        assert!(s.parameters.is_empty());
        assert_eq!(s.source_path(), Some("s.toml"));
    }

    #[test]
    fn unknown_key_is_placed_with_line_and_column() {
        let d = parse_err(&MINIMAL.replace("v = [[", "vv = [["));
        assert_eq!(d.location, Some((16, 1)));
        assert_eq!(d.field, "bounds.vv");
        let text = d.to_string();
        assert!(
            text.starts_with("s.toml:16:1: error: bounds.vv: unknown field `vv`"),
            "{text}"
        );
        assert!(
            text.ends_with("16 | vv = [[-20.0, 20.0], [-20.0, 20.0]]\n   | ^^"),
            "{text}"
        );
    }

    #[test]
    fn errors_found_by_the_caller_are_placed_at_their_key_path() {
        let s = Scenario::from_toml_str(MINIMAL, "s.toml").unwrap();
        let d = s.error_at("model", "unknown model `two-link`");
        assert_eq!(
            d.to_string(),
            "s.toml:2:9: error: model: unknown model `two-link`\n  |\n2 | model = \"two-link\"\n  |         ^^^^^^^^^^"
        );
    }

    #[test]
    fn unknown_section_is_an_error() {
        let d = parse_err(&format!("{MINIMAL}\n[observer]\ngain = 10\n"));
        assert_eq!(d.field, "observer");
        assert!(d.message.starts_with("unknown field `observer`"), "{d}");
        let d = parse_err(&format!("{MINIMAL}\n[mpc]\nhorizon = 10\n"));
        assert_eq!(d.field, "mpc.horizon");
        assert!(d.message.starts_with("unknown field `horizon`"), "{d}");
    }

    #[test]
    fn missing_keys_name_their_table() {
        let d = parse_err(&MINIMAL.replace("v = [[-20.0, 20.0], [-20.0, 20.0]]\n", ""));
        assert_eq!(
            (d.field.as_str(), d.message.as_str()),
            ("bounds", "missing field `v`")
        );
        let without_model = MINIMAL.replace("model = \"two-link\"\n", "");
        let s = Scenario::from_toml_str(&without_model, "s.toml").unwrap();
        assert_eq!(s.model, None, "the model may come from elsewhere");
    }

    #[test]
    fn malformed_bounds_and_torques_are_errors() {
        let d = parse_err(&MINIMAL.replace("[-3.0, 3.0]]\nu", "[-3.0, 3.0, 1.0]]\nu"));
        assert_eq!(d.field, "bounds.theta");
        assert_eq!(d.message, "bound [1] has 3 numbers; a bound is [lo, hi]");
        let d = parse_err(&format!("{MINIMAL}time = [1.0]\n"));
        assert_eq!(d.field, "bounds.time");
        let d = parse_err(&MINIMAL.replace("\"gravity-holding\"", "\"gravity\""));
        assert_eq!(d.field, "initial.u");
        assert!(
            d.message
                .contains("expected \"gravity-holding\" or a list of numbers and \"free\""),
            "{d}"
        );
        let d = parse_err(&MINIMAL.replace("[0, \"free\"]", "[0, \"fre\"]"));
        assert_eq!(d.field, "target.theta_dot[1]");
        assert_eq!(
            d.message,
            "invalid value: string \"fre\", expected a number or \"free\""
        );
        let d = parse_err(&format!("{MINIMAL}[transcription]\nintegrator = \"rk5\"\n"));
        assert_eq!(d.field, "transcription.integrator");
        let d = parse_err(&format!(
            "{MINIMAL}[transcription]\npath_constraints = \"everywhere\"\n"
        ));
        assert!(
            d.message
                .contains("expected one of `nodes`, `steps`, `off`"),
            "{d}"
        );
    }

    #[test]
    fn toml_syntax_errors_are_placed() {
        let d = parse_err(&MINIMAL.replace("theta = [1.0, 0.0]", "theta = [1.0, 0.0"));
        assert!(d.location.is_some(), "{d}");
        assert!(d.to_string().starts_with("s.toml:"), "{d}");
    }
}
