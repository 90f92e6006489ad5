//! The aerodynamics plugin library: exports the model kinds of `rts-aerodynamics` (listed with their ports
//! and parameters by `rts plugins`).
rts_plugin_api::export_library!(rts_aerodynamics::LIBRARY);
