//! rts aerodynamics models.
