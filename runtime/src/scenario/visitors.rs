//! Serde visitors of the scenario's value forms: a state entry (a number or
//! `"free"`), a torque (`"gravity-holding"` or entries), a bound `[lo, hi]`.

use super::Torque;
use crate::ocp::Bound;
use serde::{Deserialize, Deserializer};
use std::fmt;

impl<'de> Deserialize<'de> for Torque {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl<'de> serde::de::Visitor<'de> for Visitor {
            type Value = Torque;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("\"gravity-holding\" or a list of numbers and \"free\"")
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Torque, E> {
                match s {
                    "gravity-holding" => Ok(Torque::GravityHolding),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(s), &self)),
                }
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<Torque, A::Error> {
                let mut u = Vec::new();
                while let Some(Entry(x)) = seq.next_element()? {
                    u.push(x);
                }
                Ok(Torque::Values(u))
            }
        }
        d.deserialize_any(Visitor)
    }
}

/// A state entry: a number, or `"free"`.
struct Entry(Option<f64>);

impl<'de> Deserialize<'de> for Entry {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor;
        impl serde::de::Visitor<'_> for Visitor {
            type Value = Entry;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("a number or \"free\"")
            }
            fn visit_f64<E: serde::de::Error>(self, x: f64) -> Result<Entry, E> {
                Ok(Entry(Some(x)))
            }
            fn visit_i64<E: serde::de::Error>(self, x: i64) -> Result<Entry, E> {
                Ok(Entry(Some(x as f64)))
            }
            fn visit_u64<E: serde::de::Error>(self, x: u64) -> Result<Entry, E> {
                Ok(Entry(Some(x as f64)))
            }
            fn visit_str<E: serde::de::Error>(self, s: &str) -> Result<Entry, E> {
                match s {
                    "free" => Ok(Entry(None)),
                    _ => Err(E::invalid_value(serde::de::Unexpected::Str(s), &self)),
                }
            }
        }
        d.deserialize_any(Visitor)
    }
}

pub(super) fn entries<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Option<f64>>, D::Error> {
    Ok(Vec::<Entry>::deserialize(d)?
        .into_iter()
        .map(|Entry(x)| x)
        .collect())
}

pub(super) fn optional_entries<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<Option<f64>>>, D::Error> {
    entries(d).map(Some)
}

fn to_bound<E: serde::de::Error>(pair: &[f64]) -> Result<Bound, E> {
    match *pair {
        [lo, hi] => Ok((lo, hi)),
        _ => Err(E::custom(format!(
            "a bound is [lo, hi], got {} numbers",
            pair.len()
        ))),
    }
}

pub(super) fn bound<'de, D: Deserializer<'de>>(d: D) -> Result<Bound, D::Error> {
    to_bound(&Vec::<f64>::deserialize(d)?)
}

pub(super) fn bound_list<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Bound>, D::Error> {
    let pairs = Vec::<Vec<f64>>::deserialize(d)?;
    let mut bounds = Vec::with_capacity(pairs.len());
    for (i, pair) in pairs.iter().enumerate() {
        match **pair {
            [lo, hi] => bounds.push((lo, hi)),
            _ => {
                let n = pair.len();
                return Err(serde::de::Error::custom(format!(
                    "bound [{i}] has {n} numbers; a bound is [lo, hi]"
                )));
            }
        }
    }
    Ok(bounds)
}

pub(super) fn optional_bound_list<'de, D: Deserializer<'de>>(
    d: D,
) -> Result<Option<Vec<Bound>>, D::Error> {
    bound_list(d).map(Some)
}
