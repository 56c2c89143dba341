//! Finite MDPs and tabular inverse RL.

pub mod optim;
