//! Writers (and matching readers) for the files pedirl produces.

pub mod atomic;
pub mod mcap;
