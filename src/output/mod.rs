//! Outputs: files a run leaves behind.

pub mod atomic;
