//! rts auxiliary models.
