//! rts dynamics models.

pub mod attitude;
pub mod euler231_eom;
