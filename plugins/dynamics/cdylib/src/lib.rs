//! The dynamics plugin library: exports the models of rts-dynamics (kind `six_dof_euler231`).
rts_plugin_api::export_library!(rts_dynamics::LIBRARY);
