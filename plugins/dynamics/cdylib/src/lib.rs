//! The dynamics plugin library.
