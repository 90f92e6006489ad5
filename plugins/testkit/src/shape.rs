//! Parameter defaults and checks shared by the kinds.

use rts_plugin_api::ModelError;

/// Largest port size of `gain` (its output is computed in a stack buffer of this length).
pub(crate) const MAX_SIZE: usize = 16;

pub(crate) fn one() -> f64 {
    1.0
}

pub(crate) fn unit_one() -> String {
    "1".to_string()
}

pub(crate) fn frame_none() -> String {
    "none".to_string()
}

pub(crate) fn value() -> String {
    "value".to_string()
}

/// A port name given as parameter `param`: non-empty and without dots (the host joins
/// `instance.port`).
pub(crate) fn check_port_name(param: &str, name: &str) -> Result<(), ModelError> {
    if name.is_empty() || name.contains('.') || name.contains(char::is_whitespace) {
        return Err(ModelError::parameter(format!(
            "parameter `{param}`: port name must be non-empty, without dots or spaces, got \"{name}\""
        )));
    }
    Ok(())
}

/// A finite number given as parameter `param`.
pub(crate) fn check_finite(param: &str, v: f64) -> Result<(), ModelError> {
    if !v.is_finite() {
        return Err(ModelError::parameter(format!(
            "parameter `{param}` must be finite, got {v}"
        )));
    }
    Ok(())
}
