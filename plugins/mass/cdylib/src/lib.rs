//! The mass plugin library: exports the models of rts-mass (`constant_mass`).
rts_plugin_api::export_library!(rts_mass::LIBRARY);
