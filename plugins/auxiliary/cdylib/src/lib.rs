//! The auxiliary plugin library.
