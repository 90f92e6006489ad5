//! The mass plugin library: exports the model kinds of `rts-mass` (listed with their ports
//! and parameters by `rts plugins`).
rts_plugin_api::export_library!(rts_mass::LIBRARY);
