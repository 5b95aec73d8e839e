//! GPU-driven deferred renderer (work in progress skeleton).
pub mod assets;
pub mod handles;

pub use assets::*;
pub use handles::*;
