//! Named options over a method's defaults: the one place where option names are checked, so the
//! faces never keep lists of them. An options struct's serialized field names are its option
//! names; a misspelt name is an error that lists the valid ones.

use super::request::RequestError;
use serde::Serialize;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

/// The option names of `base` (its serialized fields), in declaration order.
pub fn names<T: Serialize>(base: &T) -> Vec<String> {
    super::metrics::json_object(base).keys().cloned().collect()
}

/// `base` with the named options of `overrides` replaced (a JSON object value merges into a
/// nested options struct field by field). `what` names the options in messages, e.g.
/// "SiPoeOptions".
///
/// # Errors
/// A name that is not an option of `base` (the message lists the valid names), or a value of
/// the wrong type or range for its option (the message names it).
pub fn apply<T: Serialize + DeserializeOwned>(
    base: &T,
    overrides: &Map<String, Value>,
    what: &str,
) -> Result<T, RequestError> {
    let internal = |e: serde_json::Error| RequestError::new(what, format!("cannot represent the options: {e}"));
    let Value::Object(mut doc) = serde_json::to_value(base).map_err(internal)? else {
        return Err(RequestError::new(what, "the options are not a struct"));
    };
    for name in overrides.keys() {
        if !doc.contains_key(name) {
            let valid: Vec<&str> = doc.keys().map(String::as_str).collect();
            return Err(RequestError::new(
                name,
                format!("not an option of {what}; the options are: {}", valid.join(", ")),
            ));
        }
    }
    let defaults = doc.clone();
    for (name, value) in overrides {
        if let Some(slot) = doc.get_mut(name) {
            merge(slot, value.clone());
        }
    }
    serde_json::from_value(Value::Object(doc)).map_err(|e| {
        // Name the option at fault: the first override that fails on its own.
        let culprit = overrides.iter().find(|(name, value)| {
            let mut one = defaults.clone();
            if let Some(slot) = one.get_mut(name.as_str()) {
                merge(slot, (*value).clone());
            }
            serde_json::from_value::<T>(Value::Object(one)).is_err()
        });
        match culprit {
            Some((name, value)) => RequestError::new(name, format!("invalid value {value}: {e}")),
            None => RequestError::new(what, format!("invalid options: {e}")),
        }
    })
}

/// Writes `value` into `slot`, object fields one by one (so a partial nested struct keeps the
/// rest of its defaults).
fn merge(slot: &mut Value, value: Value) {
    match (slot, value) {
        (Value::Object(a), Value::Object(b)) => {
            for (k, v) in b {
                match a.get_mut(&k) {
                    Some(s) => merge(s, v),
                    None => {
                        a.insert(k, v);
                    }
                }
            }
        }
        (slot, value) => *slot = value,
    }
}
