//! The chain model's keyword arguments (the command line's model and numerics flags, by the
//! same names without `--`): `n`, `kappa`, ..., `gravity`, `diameter`, `mass`,
//! `youngs_modulus`, `stepper`, `policy`, `dt`, `accuracy`.

use leidenfrost::chain::{ChainLaw, ChainParams, Numerics};
use leidenfrost::error::{Error, Result};
use leidenfrost::material::Sphere;
use serde_json::{Map, Value};

/// The sphere's and gravity's keys.
const SPHERE_KEYS: [&str; 4] = ["gravity", "diameter", "mass", "youngs_modulus"];

/// The numerics' keys.
const NUMERICS_KEYS: [&str; 4] = ["stepper", "policy", "dt", "accuracy"];

/// The chain law's keys, as it serialises.
fn law_keys() -> Vec<String> {
    match serde_json::to_value(ChainLaw::default()) {
        Ok(Value::Object(o)) => o.keys().cloned().collect(),
        _ => Vec::new(),
    }
}

/// Every key the model takes.
pub fn keys() -> Vec<String> {
    let mut k = law_keys();
    k.extend(SPHERE_KEYS.iter().map(|s| s.to_string()));
    k.extend(NUMERICS_KEYS.iter().map(|s| s.to_string()));
    k
}

fn number(key: &str, v: &Value) -> Result<f64> {
    v.as_f64().ok_or_else(|| Error::invalid(key, v, "a number"))
}

/// The chain's parameters and numerics from `kw`, validated as the command line validates its
/// flags; `hertz` says whether the caller uses Young's modulus (else giving it is refused, as
/// the command line refuses `--youngs-modulus` where it does nothing).
pub fn from_kwargs(kw: &Map<String, Value>, hertz: bool) -> Result<(ChainParams, Numerics)> {
    let law_names = law_keys();
    let mut law = Map::new();
    let mut sphere = Sphere::default();
    let mut gravity = ChainParams::default().gravity;
    let mut num = Numerics::default();
    for (k, v) in kw {
        match k.as_str() {
            k if law_names.iter().any(|n| n == k) => {
                law.insert(k.to_string(), v.clone());
            }
            "gravity" => gravity = number(k, v)?,
            "diameter" => sphere.diameter = number(k, v)?,
            "mass" => sphere.mass = number(k, v)?,
            "youngs_modulus" if !hertz => {
                return Err(Error::invalid(
                    k,
                    v,
                    "not given: the command does not use it (Young's modulus enters Hertz's \
                     formulas only, which this command does not use)",
                ));
            }
            "youngs_modulus" => sphere.youngs_modulus = number(k, v)?,
            "stepper" => {
                num.stepper = v
                    .as_str()
                    .ok_or("a name")
                    .and_then(|s| s.parse().map_err(|_| "a name"))
                    .map_err(|why| Error::invalid(k, v, why))?;
            }
            "policy" => {
                num.policy = v
                    .as_str()
                    .ok_or("a name")
                    .and_then(|s| s.parse().map_err(|_| "a name"))
                    .map_err(|why| Error::invalid(k, v, why))?;
            }
            "dt" => {
                num.dt = if v.is_null() {
                    None
                } else {
                    Some(number(k, v)?)
                }
            }
            "accuracy" => num.accuracy = number(k, v)?,
            other => {
                return Err(Error::invalid(
                    other,
                    v,
                    &format!("not a parameter of the model: one of {:?}", keys()),
                ));
            }
        }
    }
    if num.dt.is_some()
        && let Some(k) = ["accuracy", "policy"].iter().find(|k| kw.contains_key(**k))
    {
        return Err(Error::invalid(
            k,
            &kw[*k],
            "not given: the command does not use it (it chooses the steps, and dt fixes the step)",
        ));
    }
    let law: ChainLaw = serde_json::from_value(Value::Object(law)).map_err(|e| {
        Error::invalid("model", e, "the chain law's keys with values of their type")
    })?;
    let params = law.params(&sphere, gravity);
    params.validate_for_impact()?;
    num.validate()?;
    Ok((params, num))
}
