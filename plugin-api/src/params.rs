//! Reading a kind's `params` object key by key, checked against the kind's documented
//! parameters: every error names its parameter, and a key the kind does not document is
//! refused (so the documentation `rts plugins` prints cannot drift from what the kind reads).
//! The alternative, [`CreateContext::params`](crate::CreateContext::params), deserializes a
//! whole `deny_unknown_fields` struct.

use crate::error::ModelError;
use crate::model::ParamDoc;
use serde::de::DeserializeOwned;
use serde_json::{Map, Value};

/// The `params` object of one instance, checked against the kind's documented parameters.
pub struct Params<'a> {
    map: Option<&'a Map<String, Value>>,
}

impl<'a> Params<'a> {
    /// Accept `value` (an object, or null for none) if all its keys are among `known`.
    pub fn new(value: &'a Value, kind: &str, known: &[ParamDoc]) -> Result<Self, ModelError> {
        let map = match value {
            Value::Object(map) => map,
            Value::Null => return Ok(Params { map: None }),
            other => {
                return Err(ModelError::parameter(format!(
                    "the params of kind `{kind}` must be a JSON object, got {other}"
                )))
            }
        };
        if let Some(unknown) = map.keys().find(|k| !known.iter().any(|p| p.name == *k)) {
            let names: Vec<&str> = known.iter().map(|p| p.name).collect();
            let takes = if names.is_empty() {
                "it takes no parameters".to_string()
            } else {
                format!("it takes: {}", names.join(", "))
            };
            return Err(ModelError::parameter(format!(
                "unknown parameter `{unknown}` for kind `{kind}` ({takes})"
            )));
        }
        Ok(Params { map: Some(map) })
    }

    /// The value of `name`, or `None` if it is absent or null.
    pub fn optional<T: DeserializeOwned>(&self, name: &str) -> Result<Option<T>, ModelError> {
        match self.map.and_then(|m| m.get(name)) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => T::deserialize(v)
                .map(Some)
                .map_err(|e| ModelError::parameter(format!("parameter `{name}`: {e} (got {v})"))),
        }
    }

    /// The value of `name`, which must be present.
    pub fn required<T: DeserializeOwned>(&self, name: &str) -> Result<T, ModelError> {
        self.optional(name)?
            .ok_or_else(|| ModelError::parameter(format!("missing required parameter `{name}`")))
    }
}
