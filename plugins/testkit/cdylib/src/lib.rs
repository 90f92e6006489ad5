//! The testkit plugin library: exports the model kinds of `rts-testkit` (listed with their ports
//! and parameters by `rts plugins`).
rts_plugin_api::export_library!(rts_testkit::LIBRARY);
