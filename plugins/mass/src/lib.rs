//! rts mass models: the kind `constant_mass` ([`constant`]), exported as the library `mass`.

pub mod constant;

use rts_plugin_api::Library;

/// The `mass` plugin library: mass properties of a body.
pub static LIBRARY: Library = Library {
    name: "mass",
    version: env!("CARGO_PKG_VERSION"),
    kinds: &[constant::CONSTANT_MASS],
};

#[cfg(test)]
mod tests {
    use super::*;
    use rts_plugin_api::instance::StaticInstance;
    use rts_plugin_api::{CreateContext, Logger};
    use std::sync::Arc;

    /// What `rts plugins` does: create every kind from its example parameters.
    #[test]
    fn every_kind_creates_from_its_example_params() {
        for kind in LIBRARY.kinds {
            let params: serde_json::Value = serde_json::from_str(kind.example_params).unwrap();
            let ctx = CreateContext {
                kind: kind.name,
                instance: "x",
                body: "vehicle",
                params: &params,
                logger: Logger::new("x", Arc::new(|_, _, _| {})),
            };
            StaticInstance::create(&LIBRARY, &ctx).unwrap();
        }
    }
}
