//! Grid worlds: `width x height` cells, four moves, a slip model,
//! terminal and absorbing cells and state rewards.

use serde::{Deserialize, Serialize};

use super::error::TabularError;
use super::mdp::{Mdp, Transition};

/// A grid cell: column `x` (0 at the left) and row `y` (0 at the bottom).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Cell {
    /// Column.
    pub x: usize,
    /// Row.
    pub y: usize,
}

/// The four moves, in action-index order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Move {
    /// +x.
    East,
    /// +y.
    North,
    /// -x.
    West,
    /// -y.
    South,
}

impl Move {
    /// All moves; a move's position is its action index.
    pub const ALL: [Move; 4] = [Move::East, Move::North, Move::West, Move::South];

    /// The move of action `a`.
    pub fn from_action(a: usize) -> Option<Move> {
        Self::ALL.get(a).copied()
    }

    /// Its action index.
    pub fn action(self) -> usize {
        self as usize
    }

    /// The two moves at right angles.
    pub fn perpendicular(self) -> [Move; 2] {
        match self {
            Move::East | Move::West => [Move::North, Move::South],
            Move::North | Move::South => [Move::East, Move::West],
        }
    }

    /// An arrow for text reports.
    pub fn arrow(self) -> char {
        match self {
            Move::East => '>',
            Move::North => '^',
            Move::West => '<',
            Move::South => 'v',
        }
    }
}

/// Where the agent goes when the intended move fails.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SlipModel {
    /// One of the two perpendicular moves, each with half the slip mass.
    Perpendicular,
    /// One of the four moves uniformly (so the intended move gets a
    /// quarter of the slip mass on top of its success probability).
    UniformRandom,
}

/// Where episodes start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartCells {
    /// Uniformly over the cells that are neither terminal nor absorbing.
    UniformNonTerminal,
    /// Always in this cell.
    Cell(Cell),
}

/// A grid world; [`GridWorld::mdp`] builds its MDP and
/// [`GridWorld::reward`] its reward. A move into the border leaves the
/// agent in place.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridWorld {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Probability that the intended move happens.
    pub success: f64,
    /// What happens otherwise.
    pub slip: SlipModel,
    /// Cells that end the episode (their reward is paid once).
    pub terminal: Vec<Cell>,
    /// Cells the agent never leaves (their reward is paid every step).
    pub absorbing: Vec<Cell>,
    /// Non-zero state rewards; every other cell pays 0.
    pub rewards: Vec<(Cell, f64)>,
    /// Discount.
    pub gamma: f64,
    /// Start distribution.
    pub start: StartCells,
}

impl Default for GridWorld {
    /// A 5x5 grid with a terminal goal of reward 1 in the top right corner,
    /// success 0.8 with perpendicular slips, gamma 0.9.
    fn default() -> Self {
        let goal = Cell { x: 4, y: 4 };
        Self {
            width: 5,
            height: 5,
            success: 0.8,
            slip: SlipModel::Perpendicular,
            terminal: vec![goal],
            absorbing: Vec::new(),
            rewards: vec![(goal, 1.0)],
            gamma: 0.9,
            start: StartCells::UniformNonTerminal,
        }
    }
}

impl GridWorld {
    /// Number of cells (= states).
    pub fn n_states(&self) -> usize {
        self.width * self.height
    }

    /// State index of a cell (row-major from the bottom left).
    pub fn state(&self, cell: Cell) -> usize {
        cell.y * self.width + cell.x
    }

    /// Cell of a state index.
    pub fn cell(&self, state: usize) -> Cell {
        Cell { x: state % self.width, y: state / self.width }
    }

    /// The cell a move leads to (the same cell at the border).
    pub fn step(&self, cell: Cell, mv: Move) -> Cell {
        match mv {
            Move::East if cell.x + 1 < self.width => Cell { x: cell.x + 1, ..cell },
            Move::North if cell.y + 1 < self.height => Cell { y: cell.y + 1, ..cell },
            Move::West if cell.x > 0 => Cell { x: cell.x - 1, ..cell },
            Move::South if cell.y > 0 => Cell { y: cell.y - 1, ..cell },
            _ => cell,
        }
    }

    /// Checks sizes, probabilities and that every listed cell lies inside.
    pub fn validate(&self) -> Result<(), TabularError> {
        if self.width == 0 || self.height == 0 {
            return Err(TabularError::InvalidMdp(format!("grid size {}x{} is empty", self.width, self.height)));
        }
        if !(0.0..=1.0).contains(&self.success) {
            return Err(TabularError::InvalidMdp(format!("grid success must lie in [0, 1], got {}", self.success)));
        }
        let inside = |c: &Cell| c.x < self.width && c.y < self.height;
        let listed =
            self.terminal.iter().map(|c| ("terminal", c)).chain(self.absorbing.iter().map(|c| ("absorbing", c)));
        for (what, c) in listed.chain(self.rewards.iter().map(|(c, _)| ("reward", c))) {
            if !inside(c) {
                return Err(TabularError::InvalidMdp(format!(
                    "{what} cell ({}, {}) lies outside the {}x{} grid",
                    c.x, c.y, self.width, self.height
                )));
            }
        }
        if let Some(c) = self.terminal.iter().find(|c| self.absorbing.contains(c)) {
            return Err(TabularError::InvalidMdp(format!("cell ({}, {}) is both terminal and absorbing", c.x, c.y)));
        }
        if let Some((c, r)) = self.rewards.iter().find(|(_, r)| !r.is_finite()) {
            return Err(TabularError::InvalidMdp(format!("reward of cell ({}, {}) is {r}", c.x, c.y)));
        }
        if let StartCells::Cell(c) = &self.start {
            if !inside(c) {
                return Err(TabularError::InvalidMdp(format!("start cell ({}, {}) lies outside the grid", c.x, c.y)));
            }
        }
        Ok(())
    }

    /// The reward per state.
    pub fn reward(&self) -> Vec<f64> {
        let mut r = vec![0.0; self.n_states()];
        for &(c, value) in &self.rewards {
            r[self.state(c)] += value;
        }
        r
    }

    /// Probabilities of the four moves when `intended` is chosen.
    fn move_probabilities(&self, intended: Move) -> [f64; 4] {
        let mut p = [0.0; 4];
        p[intended.action()] = self.success;
        let slip = 1.0 - self.success;
        match self.slip {
            SlipModel::Perpendicular => {
                for m in intended.perpendicular() {
                    p[m.action()] += slip / 2.0;
                }
            }
            SlipModel::UniformRandom => {
                for x in &mut p {
                    *x += slip / 4.0;
                }
            }
        }
        p
    }

    /// Builds the MDP (validating first).
    pub fn mdp(&self) -> Result<Mdp, TabularError> {
        self.validate()?;
        let n = self.n_states();
        let mut terminal = vec![false; n];
        for &c in &self.terminal {
            terminal[self.state(c)] = true;
        }
        let mut absorbing = vec![false; n];
        for &c in &self.absorbing {
            absorbing[self.state(c)] = true;
        }
        let transitions = (0..n)
            .map(|s| {
                Move::ALL
                    .iter()
                    .map(|&intended| {
                        if terminal[s] {
                            Vec::new()
                        } else if absorbing[s] {
                            vec![Transition { next: s, prob: 1.0 }]
                        } else {
                            self.outcomes(s, intended)
                        }
                    })
                    .collect()
            })
            .collect();
        let start = match &self.start {
            StartCells::Cell(c) => {
                let mut p = vec![0.0; n];
                p[self.state(*c)] = 1.0;
                p
            }
            StartCells::UniformNonTerminal => {
                let free: Vec<bool> = (0..n).map(|s| !terminal[s] && !absorbing[s]).collect();
                let count = free.iter().filter(|&&f| f).count();
                if count == 0 {
                    return Err(TabularError::InvalidMdp(
                        "every cell is terminal or absorbing: nowhere to start".into(),
                    ));
                }
                free.iter().map(|&f| if f { 1.0 / count as f64 } else { 0.0 }).collect()
            }
        };
        Mdp::new(transitions, terminal, start, self.gamma)
    }

    /// Outcomes of `intended` from state `s`, merged per next state.
    fn outcomes(&self, s: usize, intended: Move) -> Vec<Transition> {
        let from = self.cell(s);
        let mut out: Vec<Transition> = Vec::with_capacity(4);
        for (mv, p) in Move::ALL.iter().zip(self.move_probabilities(intended)) {
            if p == 0.0 {
                continue;
            }
            let next = self.state(self.step(from, *mv));
            match out.iter_mut().find(|t| t.next == next) {
                Some(t) => t.prob += p,
                None => out.push(Transition { next, prob: p }),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slip_models_put_the_right_mass_on_each_neighbour() {
        let grid = GridWorld { width: 3, height: 3, terminal: vec![], rewards: vec![], ..GridWorld::default() };
        let mdp = grid.mdp().unwrap();
        let centre = grid.state(Cell { x: 1, y: 1 });
        let prob = |mdp: &Mdp, next: Cell| {
            mdp.outcomes(centre, Move::East.action())
                .iter()
                .find(|t| t.next == grid.state(next))
                .map_or(0.0, |t| t.prob)
        };
        assert!((prob(&mdp, Cell { x: 2, y: 1 }) - 0.8).abs() < 1e-12);
        assert!((prob(&mdp, Cell { x: 1, y: 2 }) - 0.1).abs() < 1e-12);
        assert!((prob(&mdp, Cell { x: 1, y: 0 }) - 0.1).abs() < 1e-12);
        assert_eq!(prob(&mdp, Cell { x: 0, y: 1 }), 0.0);

        let uniform = GridWorld { slip: SlipModel::UniformRandom, ..grid.clone() }.mdp().unwrap();
        assert!((prob(&uniform, Cell { x: 2, y: 1 }) - 0.85).abs() < 1e-12);
        assert!((prob(&uniform, Cell { x: 0, y: 1 }) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn border_moves_stay_and_terminal_absorbing_cells_behave() {
        let grid = GridWorld {
            width: 2,
            height: 2,
            success: 1.0,
            terminal: vec![Cell { x: 1, y: 1 }],
            absorbing: vec![Cell { x: 1, y: 0 }],
            rewards: vec![],
            ..GridWorld::default()
        };
        let mdp = grid.mdp().unwrap();
        assert_eq!(mdp.outcomes(0, Move::West.action()), &[Transition { next: 0, prob: 1.0 }]);
        assert!(mdp.outcomes(3, 0).is_empty());
        assert_eq!(mdp.outcomes(1, Move::North.action()), &[Transition { next: 1, prob: 1.0 }]);
        // Only the free cell (0, 0) and (0, 1) can start.
        assert_eq!(mdp.start(), &[0.5, 0.0, 0.5, 0.0]);
        assert_eq!(grid.cell(grid.state(Cell { x: 1, y: 1 })), Cell { x: 1, y: 1 });
    }

    #[test]
    fn rejects_cells_outside_the_grid() {
        let grid = GridWorld { rewards: vec![(Cell { x: 5, y: 0 }, 1.0)], ..GridWorld::default() };
        assert!(matches!(grid.mdp(), Err(TabularError::InvalidMdp(m)) if m.contains("reward cell (5, 0)")));
    }
}
