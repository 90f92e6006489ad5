//! The propulsion plugin library: exports the model kinds of `rts-propulsion` (listed with their ports
//! and parameters by `rts plugins`).
rts_plugin_api::export_library!(rts_propulsion::LIBRARY);
