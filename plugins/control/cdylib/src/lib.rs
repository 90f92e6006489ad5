//! The control plugin library: exports the models of rts-control (`pid_attitude`).
rts_plugin_api::export_library!(rts_control::LIBRARY);
