//! Writers (and matching readers) for the files pedirl produces.

pub mod atomic;
pub mod checkpoint;
pub mod lock;
pub mod mcap;
#[cfg(feature = "rerun")]
pub mod rerun;
