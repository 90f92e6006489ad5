//! The propulsion plugin library: exports the models of rts-propulsion (`fixed_motor`,
//! `spin_motors`, `force_moment_table`).
rts_plugin_api::export_library!(rts_propulsion::LIBRARY);
