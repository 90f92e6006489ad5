//! The environment plugin library: exports the models of rts-environment (`wgs84_j2`,
//! `spherical_earth`, `us76`).
rts_plugin_api::export_library!(rts_environment::LIBRARY);
