//! Storage that knows no algorithm: atomic writes, the run-directory lock,
//! checkpoints of anything that can snapshot itself, MCAP trajectory
//! files, the trajectory files of PedPy and JuPedSim, and where a
//! user-named output may be written.

pub mod atomic;
pub mod checkpoint;
pub mod ecosystem;
pub mod lock;
pub mod mcap;
pub mod output;
pub mod run_dir;
