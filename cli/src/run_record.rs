//! A run of a campaign as a JSON record — the `runs` of
//! `simulate_<controller>.json` and of a shard's partial result — and back,
//! lossless in every field the summary reads, so that merged shards give
//! the summary of one unsharded campaign bit for bit.
//!
//! Numbers are written as serde_json writes them (the shortest decimal that
//! reads back to the same f64) and read by its `float_roundtrip` parser (its
//! default one can be an ulp off); the non-finite numbers JSON lacks are the
//! strings `"inf"`, `"-inf"` and `"NaN"`, and the violation of a kind never
//! checked (−∞) is null.

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use vitrum::closed_loop::{Noise, Run, Violations};

/// What a run recorded, as written.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// Its index k in the campaign: seed + k, the (k mod len)-th noise kind.
    pub run: usize,
    noise: String,
    #[serde(rename = "T")]
    arrival: Float,
    final_state: Vec<Float>,
    violation: ViolationRecord,
    max_sigma_over_tau: Float,
    excursion: Option<Float>,
    replans: usize,
    failed_replans: usize,
    solve_seconds: Vec<Float>,
    /// Why each re-plan that made no plan kept the old one, and what each
    /// used one reported (a soft plan's excess and miss).
    messages: Vec<String>,
    error: Option<String>,
}

impl RunRecord {
    /// The record of `r`, run `k` of its campaign.
    pub fn new(k: usize, r: &Run) -> Self {
        let floats = |x: &[f64]| x.iter().copied().map(Float).collect();
        RunRecord {
            run: k,
            noise: noise_name(r.noise),
            arrival: Float(r.arrival),
            final_state: floats(&r.final_state),
            violation: ViolationRecord::from(&r.violations),
            max_sigma_over_tau: Float(r.measure_ratio),
            excursion: r.excursion.map(Float),
            replans: r.replans,
            failed_replans: r.failed_replans,
            solve_seconds: floats(&r.solve_seconds),
            messages: r.messages.clone(),
            error: r.error.clone(),
        }
    }

    /// The run, if the record says it ran under `noise` (the kind its
    /// campaign gives run k); without the trajectory, which is not
    /// recorded.
    pub fn to_run(&self, noise: Noise) -> Result<Run, String> {
        if self.noise != noise_name(noise) {
            return Err(format!(
                "run {} ran under `{}`, but the campaign's run {} takes `{}`",
                self.run,
                self.noise,
                self.run,
                noise_name(noise)
            ));
        }
        let floats = |x: &[Float]| x.iter().map(|x| x.0).collect();
        Ok(Run {
            noise,
            arrival: self.arrival.0,
            final_state: floats(&self.final_state),
            violations: Violations::from(&self.violation),
            measure_ratio: self.max_sigma_over_tau.0,
            excursion: self.excursion.map(|x| x.0),
            replans: self.replans,
            failed_replans: self.failed_replans,
            solve_seconds: floats(&self.solve_seconds),
            messages: self.messages.clone(),
            trajectory: Vec::new(),
            error: self.error.clone(),
        })
    }
}

/// A noise kind as reports name it (`Boundary { switch: 10 }`).
pub fn noise_name(noise: Noise) -> String {
    format!("{noise:?}")
}

/// The largest violation of each kind; null for a kind never checked.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ViolationRecord {
    strain: Option<Float>,
    theta: Option<Float>,
    theta_dot: Option<Float>,
    torque: Option<Float>,
    input: Option<Float>,
}

impl From<&Violations> for ViolationRecord {
    fn from(v: &Violations) -> Self {
        let checked = |x: f64| (x != f64::NEG_INFINITY).then_some(Float(x));
        ViolationRecord {
            strain: checked(v.pieces),
            theta: checked(v.theta),
            theta_dot: checked(v.theta_dot),
            torque: checked(v.torque),
            input: checked(v.input),
        }
    }
}

impl From<&ViolationRecord> for Violations {
    fn from(v: &ViolationRecord) -> Self {
        let value = |x: Option<Float>| x.map_or(f64::NEG_INFINITY, |x| x.0);
        Violations {
            pieces: value(v.strain),
            theta: value(v.theta),
            theta_dot: value(v.theta_dot),
            torque: value(v.torque),
            input: value(v.input),
        }
    }
}

/// An f64 that JSON holds whatever its value: non-finite ones as strings.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Float(f64);

impl Serialize for Float {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self.0 {
            x if x.is_finite() => s.serialize_f64(x),
            x if x.is_nan() => s.serialize_str("NaN"),
            x if x > 0.0 => s.serialize_str("inf"),
            _ => s.serialize_str("-inf"),
        }
    }
}

impl<'de> Deserialize<'de> for Float {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Number;
        impl Visitor<'_> for Number {
            type Value = Float;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(r#"a number, "inf", "-inf" or "NaN""#)
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Float, E> {
                Ok(Float(x))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> Result<Float, E> {
                Ok(Float(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> Result<Float, E> {
                Ok(Float(x as f64))
            }
            fn visit_str<E: de::Error>(self, x: &str) -> Result<Float, E> {
                match x {
                    "inf" => Ok(Float(f64::INFINITY)),
                    "-inf" => Ok(Float(f64::NEG_INFINITY)),
                    "NaN" => Ok(Float(f64::NAN)),
                    _ => Err(E::invalid_value(de::Unexpected::Str(x), &self)),
                }
            }
        }
        d.deserialize_any(Number)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn through_json<T: Serialize + for<'de> Deserialize<'de>>(x: &T) -> T {
        serde_json::from_str(&serde_json::to_string(x).unwrap()).unwrap()
    }

    #[test]
    fn every_f64_reads_back_to_its_bits() {
        // Seeded xorshift over all bit patterns, plus the usual suspects.
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut bits = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let special = [
            0.1 + 0.2,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            -0.0,
            1.0 + f64::EPSILON,
        ];
        let random = (0..100_000).map(|_| f64::from_bits(bits()));
        for x in special.into_iter().chain(random).filter(|x| !x.is_nan()) {
            assert_eq!(through_json(&Float(x)).0.to_bits(), x.to_bits(), "{x:e}");
        }
        assert!(through_json(&Float(f64::NAN)).0.is_nan());
        assert_eq!(
            serde_json::to_string(&Float(f64::NEG_INFINITY)).unwrap(),
            r#""-inf""#
        );
    }

    /// A run with numbers JSON does not hold as written.
    fn awkward_run(noise: Noise) -> Run {
        Run {
            noise,
            arrival: 0.843_030_127_755_811_3,
            final_state: vec![std::f64::consts::FRAC_PI_2, f64::INFINITY, -1e-300],
            violations: Violations {
                input: -0.1 / 3.0,
                ..Violations::NONE
            },
            measure_ratio: 0.936_5,
            excursion: Some(f64::INFINITY),
            replans: 3,
            failed_replans: 2,
            solve_seconds: vec![0.004_1, 1.0 / 7.0],
            messages: vec![
                "re-plan at t = 0.1 s kept the last plan: \"locally infeasible\"".into(),
            ],
            trajectory: Vec::new(),
            error: Some("the integrator failed".into()),
        }
    }

    #[test]
    fn a_run_reads_back_as_it_was() {
        let noise = Noise::Boundary { switch: 10 };
        let run = awkward_run(noise);
        let record: RunRecord = through_json(&RunRecord::new(7, &run));
        assert_eq!(record.run, 7);
        assert_eq!(record.to_run(noise), Ok(run));
        let wrong = record.to_run(Noise::Greedy).unwrap_err();
        assert_eq!(
            wrong,
            "run 7 ran under `Boundary { switch: 10 }`, but the campaign's run 7 takes `Greedy`"
        );
    }

    #[test]
    fn a_record_with_a_bad_number_is_an_error() {
        let mut v = serde_json::to_value(RunRecord::new(0, &awkward_run(Noise::Zero))).unwrap();
        v["T"] = "soon".into();
        let e = serde_json::from_value::<RunRecord>(v)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(r#"expected a number, "inf", "-inf" or "NaN""#),
            "{e}"
        );
    }
}
