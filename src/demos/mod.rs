//! Demonstrations: recorded pedestrian trajectories turned into the
//! [`TrajectorySet`](crate::trajectory::TrajectorySet)s that inverse
//! reinforcement learning imitates.
//!
//! The pipeline is import, select, resample:
//!
//! 1. [`import`] reads a recording (Juelich/PeTrack text, CSV, ETH/UCY),
//!    converts it to metres and seconds, applies a [`DatasetTransform`](crate::trajectory::DatasetTransform) that
//!    puts it into the scenario's frame, repairs what can be repaired safely
//!    and counts every repair in an [`ImportReport`](import::ImportReport).
//! 2. [`select`](crate::trajectory::select) keeps the trajectories that match a scenario's flow
//!    (direction of travel, start and end regions, time window, length).
//! 3. [`resample`] smooths tracking noise and puts each trajectory on the
//!    simulator's control step, so per-step feature expectations of the
//!    demonstrations and of the simulated episodes are comparable.
//! 4. [`replay`] places the agent on each resampled sample and records what
//!    it senses and which action explains each step, checking that no walk
//!    passes through a wall.
//!
//! [`synth`] generates seeded, human-like reference walks for the default
//! maze (synthetic, for tests and examples; real studies import real traces).

pub mod import;
pub mod replay;
pub mod resample;
pub mod synth;
