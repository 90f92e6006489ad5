//! The aerodynamics plugin library: exports the models of rts-aerodynamics
//! (`constant_coefficients`).
rts_plugin_api::export_library!(rts_aerodynamics::LIBRARY);
