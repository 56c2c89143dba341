//! Writers (and matching readers) for the files pedirl produces.

pub mod atomic;
pub mod checkpoint;
pub mod lock;
pub mod mcap;
pub mod plot;
