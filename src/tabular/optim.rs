//! Linear, quadratic and second-order-cone programs solved by the
//! clarabel interior-point solver.
//!
//! [`Program`] collects a problem in natural form (minimise
//! `0.5 x'Px + q'x` subject to `a'x <= b`, `a'x >= b`, `a'x = b` and
//! `||x_S||_2 <= t` or `<= c`) and translates it to clarabel's standard
//! conic form `Ax + s = b, s in K`. The IRL solvers (LP-IRL, max-margin
//! apprenticeship learning and its mixture step) build their programs here,
//! so none of them touches clarabel directly.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// Errors of building or solving a [`Program`].
#[derive(Debug, thiserror::Error)]
pub enum OptimError {
    /// A term names a variable the program does not have.
    #[error("variable index {index} out of range: the program has {n_vars} variables")]
    BadVariable {
        /// The offending index.
        index: usize,
        /// Variables in the program.
        n_vars: usize,
    },
    /// A coefficient or bound is NaN or infinite.
    #[error("non-finite coefficient in {what}")]
    NonFinite {
        /// Where it was found.
        what: &'static str,
    },
    /// clarabel refused the problem data or settings.
    #[error("solver setup failed: {0}")]
    Setup(String),
    /// The constraints admit no point.
    #[error("the program is infeasible (solver status {0:?})")]
    Infeasible(SolverStatus),
    /// The objective is unbounded below.
    #[error("the program is unbounded (solver status {0:?})")]
    Unbounded(SolverStatus),
    /// The solver stopped without a solution (iteration limit, numerics).
    #[error("the solver stopped without a solution (status {0:?})")]
    NotSolved(SolverStatus),
}

impl From<OptimError> for super::TabularError {
    fn from(e: OptimError) -> Self {
        super::TabularError::Optimisation(e.to_string())
    }
}

/// Solver settings.
#[derive(Debug, Clone, PartialEq)]
pub struct OptimConfig {
    /// Interior-point iteration limit.
    pub max_iter: u32,
    /// Absolute and relative gap tolerance.
    pub gap_tolerance: f64,
    /// Primal and dual feasibility tolerance.
    pub feasibility_tolerance: f64,
    /// Accept clarabel's reduced-accuracy "almost solved" result.
    pub accept_almost_solved: bool,
}

impl Default for OptimConfig {
    fn default() -> Self {
        Self { max_iter: 200, gap_tolerance: 1e-8, feasibility_tolerance: 1e-8, accept_almost_solved: true }
    }
}

impl OptimConfig {
    fn settings(&self) -> Result<DefaultSettings<f64>, OptimError> {
        DefaultSettingsBuilder::default()
            .verbose(false)
            .max_iter(self.max_iter)
            .tol_gap_abs(self.gap_tolerance)
            .tol_gap_rel(self.gap_tolerance)
            .tol_feas(self.feasibility_tolerance)
            .build()
            .map_err(|e| OptimError::Setup(e.to_string()))
    }
}

/// A sparse linear expression: `(variable, coefficient)` pairs.
pub type Terms = [(usize, f64)];

/// One second-order cone `||x_S||_2 <= bound`.
#[derive(Debug, Clone)]
struct NormBound {
    vars: Vec<usize>,
    bound: NormRhs,
}

#[derive(Debug, Clone, Copy)]
enum NormRhs {
    Constant(f64),
    Variable(usize),
}

/// An optimisation problem over `n` real variables (see the module docs).
#[derive(Debug, Clone)]
pub struct Program {
    n: usize,
    linear: Vec<f64>,
    quadratic: Vec<(usize, usize, f64)>,
    equalities: Vec<(Vec<(usize, f64)>, f64)>,
    inequalities: Vec<(Vec<(usize, f64)>, f64)>,
    norms: Vec<NormBound>,
}

/// The optimum of a [`Program`].
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// Optimal variable values.
    pub x: Vec<f64>,
    /// Objective value at `x`.
    pub objective: f64,
    /// Interior-point iterations used.
    pub iterations: u32,
}

impl Program {
    /// An empty program (objective zero, no constraints) over `n` variables.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            linear: vec![0.0; n],
            quadratic: Vec::new(),
            equalities: Vec::new(),
            inequalities: Vec::new(),
            norms: Vec::new(),
        }
    }

    /// Number of variables.
    pub fn n_vars(&self) -> usize {
        self.n
    }

    fn check_var(&self, index: usize) -> Result<(), OptimError> {
        if index < self.n {
            Ok(())
        } else {
            Err(OptimError::BadVariable { index, n_vars: self.n })
        }
    }

    fn check_terms(&self, terms: &Terms, rhs: f64, what: &'static str) -> Result<Vec<(usize, f64)>, OptimError> {
        for &(i, a) in terms {
            self.check_var(i)?;
            if !a.is_finite() {
                return Err(OptimError::NonFinite { what });
            }
        }
        if !rhs.is_finite() {
            return Err(OptimError::NonFinite { what });
        }
        Ok(terms.to_vec())
    }

    /// Adds `c` to the linear objective coefficient of variable `i`.
    pub fn add_linear(&mut self, i: usize, c: f64) -> Result<(), OptimError> {
        self.check_var(i)?;
        if !c.is_finite() {
            return Err(OptimError::NonFinite { what: "linear objective" });
        }
        self.linear[i] += c;
        Ok(())
    }

    /// Adds `v * x_i * x_j` to the objective (`v x_i^2` when `i == j`), so
    /// `0.5 x'Px` is built term by term; `P` must stay positive semidefinite.
    pub fn add_quadratic(&mut self, i: usize, j: usize, v: f64) -> Result<(), OptimError> {
        self.check_var(i)?;
        self.check_var(j)?;
        if !v.is_finite() {
            return Err(OptimError::NonFinite { what: "quadratic objective" });
        }
        // clarabel reads the upper triangle of P, and 0.5 x'Px: a term
        // v x_i x_j is P_ij = v (i < j), and v x_i^2 is P_ii = 2v.
        let (r, c) = if i <= j { (i, j) } else { (j, i) };
        let entry = if r == c { 2.0 * v } else { v };
        self.quadratic.push((r, c, entry));
        Ok(())
    }

    /// Constraint `terms . x <= rhs`.
    pub fn le(&mut self, terms: &Terms, rhs: f64) -> Result<(), OptimError> {
        let row = self.check_terms(terms, rhs, "inequality")?;
        self.inequalities.push((row, rhs));
        Ok(())
    }

    /// Constraint `terms . x >= rhs`.
    pub fn ge(&mut self, terms: &Terms, rhs: f64) -> Result<(), OptimError> {
        let row = self.check_terms(terms, rhs, "inequality")?;
        self.inequalities.push((row.into_iter().map(|(i, a)| (i, -a)).collect(), -rhs));
        Ok(())
    }

    /// Constraint `terms . x = rhs`.
    pub fn eq(&mut self, terms: &Terms, rhs: f64) -> Result<(), OptimError> {
        let row = self.check_terms(terms, rhs, "equality")?;
        self.equalities.push((row, rhs));
        Ok(())
    }

    /// Box constraint `lo <= x_i <= hi`.
    pub fn bounds(&mut self, i: usize, lo: f64, hi: f64) -> Result<(), OptimError> {
        self.ge(&[(i, 1.0)], lo)?;
        self.le(&[(i, 1.0)], hi)
    }

    /// Second-order cone `||x_vars||_2 <= bound`.
    pub fn norm_le_const(&mut self, vars: &[usize], bound: f64) -> Result<(), OptimError> {
        for &i in vars {
            self.check_var(i)?;
        }
        if !bound.is_finite() {
            return Err(OptimError::NonFinite { what: "norm bound" });
        }
        self.norms.push(NormBound { vars: vars.to_vec(), bound: NormRhs::Constant(bound) });
        Ok(())
    }

    /// Second-order cone `||x_vars||_2 <= x_t`.
    pub fn norm_le_var(&mut self, vars: &[usize], t: usize) -> Result<(), OptimError> {
        for &i in vars {
            self.check_var(i)?;
        }
        self.check_var(t)?;
        self.norms.push(NormBound { vars: vars.to_vec(), bound: NormRhs::Variable(t) });
        Ok(())
    }

    /// Solves the program.
    pub fn solve(&self, config: &OptimConfig) -> Result<Solution, OptimError> {
        // Rows in cone order: equalities (zero cone), inequalities
        // (nonnegative cone), then one block per norm bound.
        let mut rows_i = Vec::new();
        let mut cols_j = Vec::new();
        let mut vals = Vec::new();
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let mut push_row = |terms: &[(usize, f64)], rhs: f64, b: &mut Vec<f64>| {
            let r = b.len();
            for &(j, a) in terms {
                rows_i.push(r);
                cols_j.push(j);
                vals.push(a);
            }
            b.push(rhs);
        };
        for (terms, rhs) in &self.equalities {
            push_row(terms, *rhs, &mut b);
        }
        if !self.equalities.is_empty() {
            cones.push(SupportedConeT::ZeroConeT(self.equalities.len()));
        }
        for (terms, rhs) in &self.inequalities {
            push_row(terms, *rhs, &mut b);
        }
        if !self.inequalities.is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(self.inequalities.len()));
        }
        for norm in &self.norms {
            // s = b - Ax = (t, x_S) lies in the second-order cone.
            match norm.bound {
                NormRhs::Constant(c) => push_row(&[], c, &mut b),
                NormRhs::Variable(t) => push_row(&[(t, -1.0)], 0.0, &mut b),
            }
            for &i in &norm.vars {
                push_row(&[(i, -1.0)], 0.0, &mut b);
            }
            cones.push(SupportedConeT::SecondOrderConeT(norm.vars.len() + 1));
        }
        let m = b.len();
        let a = CscMatrix::new_from_triplets(m, self.n, rows_i, cols_j, vals);
        let (pi, pj, pv) =
            self.quadratic.iter().fold((Vec::new(), Vec::new(), Vec::new()), |(mut pi, mut pj, mut pv), &(i, j, v)| {
                pi.push(i);
                pj.push(j);
                pv.push(v);
                (pi, pj, pv)
            });
        let p = CscMatrix::new_from_triplets(self.n, self.n, pi, pj, pv);
        let mut solver = DefaultSolver::new(&p, &self.linear, &a, &b, &cones, config.settings()?)
            .map_err(|e| OptimError::Setup(e.to_string()))?;
        solver.solve();
        let status = solver.solution.status;
        match status {
            SolverStatus::Solved => {}
            SolverStatus::AlmostSolved if config.accept_almost_solved => {}
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                return Err(OptimError::Infeasible(status))
            }
            SolverStatus::DualInfeasible | SolverStatus::AlmostDualInfeasible => {
                return Err(OptimError::Unbounded(status))
            }
            _ => return Err(OptimError::NotSolved(status)),
        }
        Ok(Solution {
            x: solver.solution.x.clone(),
            objective: solver.solution.obj_val,
            iterations: solver.solution.iterations,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() < 1e-6
    }

    #[test]
    fn lp_optimum_sits_on_a_vertex() {
        // max x + y s.t. x + 2y <= 4, 3x + y <= 6, x, y >= 0: optimum (1.6, 1.2).
        let mut p = Program::new(2);
        p.add_linear(0, -1.0).unwrap();
        p.add_linear(1, -1.0).unwrap();
        p.le(&[(0, 1.0), (1, 2.0)], 4.0).unwrap();
        p.le(&[(0, 3.0), (1, 1.0)], 6.0).unwrap();
        p.ge(&[(0, 1.0)], 0.0).unwrap();
        p.ge(&[(1, 1.0)], 0.0).unwrap();
        let s = p.solve(&OptimConfig::default()).unwrap();
        assert!(close(s.x[0], 1.6) && close(s.x[1], 1.2), "{:?}", s.x);
        assert!(close(s.objective, -2.8));
    }

    #[test]
    fn qp_projects_onto_a_simplex() {
        // min ||x - (1, 0.4)||^2 over the simplex: (0.8, 0.2).
        let mut p = Program::new(2);
        for (i, c) in [(0, 1.0), (1, 0.4)] {
            p.add_quadratic(i, i, 1.0).unwrap();
            p.add_linear(i, -2.0 * c).unwrap();
            p.ge(&[(i, 1.0)], 0.0).unwrap();
        }
        p.eq(&[(0, 1.0), (1, 1.0)], 1.0).unwrap();
        let s = p.solve(&OptimConfig::default()).unwrap();
        assert!(close(s.x[0], 0.8) && close(s.x[1], 0.2), "{:?}", s.x);
    }

    #[test]
    fn cross_terms_enter_once() {
        // min x^2 + x y + y^2 - 3x: gradient 2x + y = 3, x + 2y = 0 -> (2, -1).
        let mut p = Program::new(2);
        p.add_quadratic(0, 0, 1.0).unwrap();
        p.add_quadratic(1, 0, 1.0).unwrap();
        p.add_quadratic(1, 1, 1.0).unwrap();
        p.add_linear(0, -3.0).unwrap();
        let s = p.solve(&OptimConfig::default()).unwrap();
        assert!(close(s.x[0], 2.0) && close(s.x[1], -1.0), "{:?}", s.x);
    }

    #[test]
    fn second_order_cone_bounds_the_norm() {
        // max 3x + 4y s.t. ||(x, y)|| <= 2: (1.2, 1.6), value 10.
        let mut p = Program::new(2);
        p.add_linear(0, -3.0).unwrap();
        p.add_linear(1, -4.0).unwrap();
        p.norm_le_const(&[0, 1], 2.0).unwrap();
        let s = p.solve(&OptimConfig::default()).unwrap();
        assert!(close(s.x[0], 1.2) && close(s.x[1], 1.6), "{:?}", s.x);
        // Same with the bound as a variable fixed to 2.
        let mut p = Program::new(3);
        p.add_linear(0, -3.0).unwrap();
        p.add_linear(1, -4.0).unwrap();
        p.eq(&[(2, 1.0)], 2.0).unwrap();
        p.norm_le_var(&[0, 1], 2).unwrap();
        let s = p.solve(&OptimConfig::default()).unwrap();
        assert!(close(s.objective, -10.0), "{}", s.objective);
    }

    #[test]
    fn infeasible_and_unbounded_are_reported() {
        let mut p = Program::new(1);
        p.ge(&[(0, 1.0)], 2.0).unwrap();
        p.le(&[(0, 1.0)], 1.0).unwrap();
        assert!(matches!(p.solve(&OptimConfig::default()), Err(OptimError::Infeasible(_))));
        let mut p = Program::new(1);
        p.add_linear(0, -1.0).unwrap();
        assert!(matches!(p.solve(&OptimConfig::default()), Err(OptimError::Unbounded(_))));
    }

    #[test]
    fn bad_input_is_rejected_before_solving() {
        let mut p = Program::new(2);
        assert!(matches!(p.le(&[(2, 1.0)], 0.0), Err(OptimError::BadVariable { index: 2, n_vars: 2 })));
        assert!(matches!(p.add_linear(0, f64::NAN), Err(OptimError::NonFinite { .. })));
        assert!(matches!(p.eq(&[(0, 1.0)], f64::INFINITY), Err(OptimError::NonFinite { .. })));
    }
}
