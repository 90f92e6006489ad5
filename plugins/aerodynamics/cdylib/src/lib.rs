//! The aerodynamics plugin library.
