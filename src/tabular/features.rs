//! State feature maps `phi(s)`: a reward is linear in them,
//! `R(s) = theta . phi(s)`.

use serde::{Deserialize, Serialize};

use super::error::{check_len, TabularError};
use super::grid::GridWorld;

/// A dense `n_states x n_features` feature matrix, row-major. In JSON it
/// is the list of rows, validated on reading like [`FeatureMap::custom`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Vec<Vec<f64>>", into = "Vec<Vec<f64>>")]
pub struct FeatureMap {
    n_states: usize,
    n_features: usize,
    values: Vec<f64>,
}

impl FeatureMap {
    /// One indicator feature per state (the identity matrix).
    pub fn one_hot(n_states: usize) -> Self {
        let mut values = vec![0.0; n_states * n_states];
        for s in 0..n_states {
            values[s * n_states + s] = 1.0;
        }
        Self { n_states, n_features: n_states, values }
    }

    /// One indicator feature per `block x block` macro-cell of a grid
    /// (the last row and column of blocks may be smaller).
    pub fn macro_cells(grid: &GridWorld, block: usize) -> Result<Self, TabularError> {
        if block == 0 {
            return Err(TabularError::InvalidFeatures("macro-cell size must be at least 1".into()));
        }
        let bx = grid.width.div_ceil(block);
        let by = grid.height.div_ceil(block);
        let n_states = grid.n_states();
        let n_features = bx * by;
        let mut values = vec![0.0; n_states * n_features];
        for s in 0..n_states {
            let c = grid.cell(s);
            let f = (c.y / block) * bx + c.x / block;
            values[s * n_features + f] = 1.0;
        }
        Ok(Self { n_states, n_features, values })
    }

    /// A custom matrix: one row of `n_features` finite values per state.
    pub fn custom(rows: Vec<Vec<f64>>) -> Result<Self, TabularError> {
        let n_states = rows.len();
        let n_features = rows.first().map_or(0, Vec::len);
        if n_states == 0 || n_features == 0 {
            return Err(TabularError::InvalidFeatures("the matrix is empty".into()));
        }
        let mut values = Vec::with_capacity(n_states * n_features);
        for (s, row) in rows.into_iter().enumerate() {
            if row.len() != n_features {
                return Err(TabularError::InvalidFeatures(format!(
                    "row {s} has {} features, row 0 has {n_features}",
                    row.len()
                )));
            }
            if let Some(f) = row.iter().position(|v| !v.is_finite()) {
                return Err(TabularError::InvalidFeatures(format!("feature {f} of state {s} is not finite")));
            }
            values.extend(row);
        }
        Ok(Self { n_states, n_features, values })
    }

    /// Number of states.
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of features.
    pub fn n_features(&self) -> usize {
        self.n_features
    }

    /// `phi(s)`.
    pub fn row(&self, s: usize) -> &[f64] {
        &self.values[s * self.n_features..(s + 1) * self.n_features]
    }

    /// Checks that the map has one row per state of an MDP.
    pub fn check_states(&self, n_states: usize) -> Result<(), TabularError> {
        check_len("feature map", n_states, self.n_states)
    }

    /// The reward `R(s) = theta . phi(s)`.
    pub fn reward(&self, theta: &[f64]) -> Result<Vec<f64>, TabularError> {
        check_len("reward weights", self.n_features, theta.len())?;
        Ok((0..self.n_states).map(|s| dot(self.row(s), theta)).collect())
    }

    /// `Phi^T d`: feature expectations of a state distribution or count.
    pub fn expectation(&self, d: &[f64]) -> Result<Vec<f64>, TabularError> {
        check_len("state weights", self.n_states, d.len())?;
        let mut mu = vec![0.0; self.n_features];
        for (s, &w) in d.iter().enumerate() {
            for (m, &phi) in mu.iter_mut().zip(self.row(s)) {
                *m += w * phi;
            }
        }
        Ok(mu)
    }
}

impl TryFrom<Vec<Vec<f64>>> for FeatureMap {
    type Error = TabularError;

    fn try_from(rows: Vec<Vec<f64>>) -> Result<Self, TabularError> {
        FeatureMap::custom(rows)
    }
}

impl From<FeatureMap> for Vec<Vec<f64>> {
    fn from(map: FeatureMap) -> Self {
        map.values.chunks(map.n_features).map(<[f64]>::to_vec).collect()
    }
}

/// Inner product.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn macro_cells_group_blocks_and_reward_is_linear() {
        let grid = GridWorld { width: 3, height: 3, ..GridWorld::default() };
        let f = FeatureMap::macro_cells(&grid, 2).unwrap();
        assert_eq!(f.n_features(), 4);
        // (2, 2) is in the top right block, (1, 1) in the bottom left one.
        assert_eq!(f.row(8), &[0.0, 0.0, 0.0, 1.0]);
        assert_eq!(f.row(4), &[1.0, 0.0, 0.0, 0.0]);
        let r = f.reward(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(r[8], 4.0);
        assert_eq!(f.expectation(&[1.0; 9]).unwrap(), vec![4.0, 2.0, 2.0, 1.0]);
    }

    #[test]
    fn custom_rejects_ragged_rows_and_one_hot_is_identity() {
        assert!(FeatureMap::custom(vec![vec![1.0, 2.0], vec![1.0]]).is_err());
        assert!(FeatureMap::custom(vec![vec![f64::NAN]]).is_err());
        let f = FeatureMap::one_hot(3);
        assert_eq!(f.reward(&[5.0, 6.0, 7.0]).unwrap(), vec![5.0, 6.0, 7.0]);
        assert!(f.reward(&[1.0]).is_err());
        let json = serde_json::to_string(&f).unwrap();
        assert_eq!(json, "[[1.0,0.0,0.0],[0.0,1.0,0.0],[0.0,0.0,1.0]]");
        assert_eq!(serde_json::from_str::<FeatureMap>(&json).unwrap(), f);
        assert!(serde_json::from_str::<FeatureMap>("[[1.0],[2.0,3.0]]").is_err());
    }
}
