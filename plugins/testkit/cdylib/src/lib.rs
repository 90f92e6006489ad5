//! The testkit plugin library: exports the test models of rts-testkit (`exponential`,
//! `constant`, `gain`, `panic_after`, `nan_after`, `domain_above`).
rts_plugin_api::export_library!(rts_testkit::LIBRARY);
