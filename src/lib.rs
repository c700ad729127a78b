//! granconv: event-driven simulation of granular gases of inelastic hard
//! disks under gravity, and the measurement of convection in them
//! (Ramírez, Risso & Cordero, PRL 85, 1230 (2000); see MODEL.md).

pub mod analysis;
pub mod boundary;
pub mod cli;
pub mod collision;
pub mod engine;
pub mod io;
pub mod observe;
pub mod plot;
pub mod run;
pub mod sweep;
pub mod validate;
