//! The auxiliary plugin library: exports the models of rts-auxiliary (kind `standard_outputs`).
rts_plugin_api::export_library!(rts_auxiliary::LIBRARY);
