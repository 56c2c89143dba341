//! Storage that knows no algorithm: atomic writes, the run-directory lock,
//! checkpoints of anything that can snapshot itself, and MCAP trajectory
//! files, and where a user-named output may be written.

pub mod atomic;
pub mod checkpoint;
pub mod lock;
pub mod mcap;
pub mod output;
pub mod run_dir;
