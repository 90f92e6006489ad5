//! The dynamics plugin library: exports the model kinds of `rts-dynamics` (listed with their ports
//! and parameters by `rts plugins`).
rts_plugin_api::export_library!(rts_dynamics::LIBRARY);
