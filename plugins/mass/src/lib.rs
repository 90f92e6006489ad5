//! rts mass models.
