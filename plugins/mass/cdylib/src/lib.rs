//! The mass plugin library.
