//! A small sparse QP front end over clarabel: rows and quadratic terms added one by one, and
//! "soft" rows that a relaxed solve may violate at a price (the least-violating solution when
//! the hard problem is infeasible).
//!
//! The problem is `min ½ xᵀPx + cᵀx` subject to `A x ≤ b`; with relaxation each soft row `a·x ≤ b` becomes `a·x − s ≤ b`, `s ≥ 0`, and the objective gains
//! `ρ₁ s + ρ₂ s²`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// One linear row: (column, coefficient) pairs and the right-hand side.
#[derive(Clone, Debug, PartialEq)]
struct Row {
    terms: Vec<(usize, f64)>,
    rhs: f64,
    soft: bool,
}

/// The problem under construction.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Qp {
    n: usize,
    /// Upper-triangle entries of P, (row, col, value), duplicates summed.
    p: Vec<(usize, usize, f64)>,
    c: Vec<f64>,
    le: Vec<Row>,
}

/// What a solve returned.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct QpSolution {
    /// The primal solution (the first `n` entries; slacks follow when relaxed).
    pub x: Vec<f64>,
    /// Whether clarabel reached full (true) or reduced (false) accuracy.
    pub full_accuracy: bool,
    /// Interior-point iterations.
    pub iterations: u32,
    /// Largest soft-row violation (relaxed solves; 0 otherwise).
    pub max_violation: f64,
}

/// Why a solve gave no solution.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct QpFailure {
    /// clarabel's status, as text.
    pub status: String,
    /// Iterations spent.
    pub iterations: u32,
}

impl Qp {
    /// An empty problem in `n` variables.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            c: vec![0.0; n],
            ..Self::default()
        }
    }

    /// Adds `v` to `P[i][j]` and `P[j][i]` (one entry when `i == j`): the objective gains
    /// `v·x_i·x_j` for `i ≠ j` and `½ v x_i²` for `i = j`.
    pub fn add_p(&mut self, i: usize, j: usize, v: f64) {
        if v != 0.0 {
            self.p.push((i.min(j), i.max(j), v));
        }
    }

    /// Adds `v` to the linear cost of `x_i`.
    pub fn add_c(&mut self, i: usize, v: f64) {
        self.c[i] += v;
    }

    /// Adds `w·‖M x_cols − t‖²` for a dense matrix `m` (rows × cols.len()) acting on the
    /// variables `cols`.
    pub fn add_least_squares(
        &mut self,
        m: &ct_types::na::DMatrix<f64>,
        cols: &[usize],
        t: &ct_types::na::DVector<f64>,
        w: f64,
    ) {
        let mtm = m.transpose() * m;
        let mtt = m.transpose() * t;
        for a in 0..cols.len() {
            for b in a..cols.len() {
                self.add_p(cols[a], cols[b], 2.0 * w * mtm[(a, b)]);
            }
            self.add_c(cols[a], -2.0 * w * mtt[a]);
        }
    }

    /// Adds `w·(terms·x + constant)²` (distinct columns in `terms`).
    pub fn add_square(&mut self, terms: &[(usize, f64)], constant: f64, w: f64) {
        for (a, &(i, ci)) in terms.iter().enumerate() {
            self.add_p(i, i, 2.0 * w * ci * ci);
            self.add_c(i, 2.0 * w * constant * ci);
            for &(j, cj) in &terms[a + 1..] {
                self.add_p(i, j, 2.0 * w * ci * cj);
            }
        }
    }

    /// Adds the inequality `terms·x ≤ rhs`; returns its index among the inequalities.
    pub fn le(&mut self, terms: Vec<(usize, f64)>, rhs: f64, soft: bool) -> usize {
        self.le.push(Row { terms, rhs, soft });
        self.le.len() - 1
    }

    /// The value of inequality `row`'s left side at `x`, minus its right side (≤ 0 when met).
    pub fn le_residual(&self, row: usize, x: &[f64]) -> f64 {
        let r = &self.le[row];
        r.terms.iter().map(|&(j, a)| a * x[j]).sum::<f64>() - r.rhs
    }

    /// Whether every number in the problem is finite.
    pub fn is_finite(&self) -> bool {
        self.p.iter().all(|t| t.2.is_finite())
            && self.c.iter().all(|v| v.is_finite())
            && self
                .le
                .iter()
                .all(|r| r.rhs.is_finite() && r.terms.iter().all(|t| t.1.is_finite()))
    }

    /// Solves; with `relax = Some((ρ₁, ρ₂))` the soft rows get priced slacks.
    pub fn solve(
        &self,
        relax: Option<(f64, f64)>,
        max_iterations: u32,
    ) -> Result<QpSolution, QpFailure> {
        let soft: Vec<usize> = if relax.is_some() {
            (0..self.le.len()).filter(|&r| self.le[r].soft).collect()
        } else {
            Vec::new()
        };
        let nx = self.n + soft.len();
        let mut p = self.p.clone();
        let mut c = self.c.clone();
        c.resize(nx, 0.0);
        let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); nx];
        let mut b = Vec::with_capacity(self.le.len() + soft.len());
        for (r, row) in self.le.iter().enumerate() {
            for &(j, a) in &row.terms {
                cols[j].push((r, a));
            }
            b.push(row.rhs);
        }
        if let Some((rho1, rho2)) = relax {
            for (k, &r) in soft.iter().enumerate() {
                let s = self.n + k;
                cols[s].push((r, -1.0));
                cols[s].push((b.len(), -1.0));
                b.push(0.0);
                c[s] = rho1;
                p.push((s, s, 2.0 * rho2));
            }
        }
        let m = b.len();
        let a = csc_from_columns(m, &cols);
        let pm = csc_upper(nx, &p);
        let cones = [SupportedConeT::NonnegativeConeT(m)];
        let settings = DefaultSettings {
            verbose: false,
            max_iter: max_iterations,
            presolve_enable: false,
            // Sub-micrometre accuracy is plenty for a 20 Hz arm command and saves an iteration.
            tol_gap_abs: 1e-7,
            tol_gap_rel: 1e-7,
            tol_feas: 1e-7,
            // The KKT systems are small and well scaled: iterative refinement cost a quarter of
            // the solve time and changed no result in the tracking tests.
            iterative_refinement_enable: false,
            ..DefaultSettings::default()
        };
        let mut solver =
            DefaultSolver::new(&pm, &c, &a, &b, &cones, settings).map_err(|e| QpFailure {
                status: format!("setup: {e:?}"),
                iterations: 0,
            })?;
        solver.solve();
        let sol = &solver.solution;
        match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved
                if sol.x.iter().all(|v| v.is_finite()) =>
            {
                let max_violation = (self.n..nx).map(|s| sol.x[s]).fold(0.0, f64::max);
                Ok(QpSolution {
                    x: sol.x[..self.n].to_vec(),
                    full_accuracy: sol.status == SolverStatus::Solved,
                    iterations: sol.iterations,
                    max_violation,
                })
            }
            status => Err(QpFailure {
                status: format!("{status:?}"),
                iterations: sol.iterations,
            }),
        }
    }
}

/// CSC from per-column (row, value) lists (rows sorted within each column, duplicates summed).
fn csc_from_columns(m: usize, cols: &[Vec<(usize, f64)>]) -> CscMatrix<f64> {
    let mut colptr = Vec::with_capacity(cols.len() + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for col in cols {
        let mut entries = col.clone();
        entries.sort_by_key(|e| e.0);
        for (r, v) in entries {
            if rowval.len() > *colptr.last().unwrap_or(&0) && rowval.last() == Some(&r) {
                if let Some(last) = nzval.last_mut() {
                    *last += v;
                }
            } else {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, cols.len(), colptr, rowval, nzval)
}

/// The upper-triangular CSC of P from (row ≤ col, value) entries.
fn csc_upper(n: usize, entries: &[(usize, usize, f64)]) -> CscMatrix<f64> {
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for &(i, j, v) in entries {
        cols[j].push((i, v));
    }
    csc_from_columns(n, &cols)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_box_constrained_qp_and_its_relaxation() {
        // min (x0 − 2)² + (x1 − 1)² s.t. x0 + x1 ≤ 1 (soft), x0 − x1 = 0 (two hard rows).
        let mut qp = Qp::new(2);
        qp.add_p(0, 0, 2.0);
        qp.add_p(1, 1, 2.0);
        qp.add_c(0, -4.0);
        qp.add_c(1, -2.0);
        qp.le(vec![(0, 1.0), (1, -1.0)], 0.0, false);
        qp.le(vec![(0, -1.0), (1, 1.0)], 0.0, false);
        let row = qp.le(vec![(0, 1.0), (1, 1.0)], 1.0, true);
        let s = qp.solve(None, 50).expect("solved");
        assert!(
            (s.x[0] - 0.5).abs() < 1e-6 && (s.x[1] - 0.5).abs() < 1e-6,
            "{:?}",
            s.x
        );
        assert!(qp.le_residual(row, &s.x).abs() < 1e-6);
        // Contradict it: x0 + x1 ≥ 3 as a hard row makes it infeasible; relaxed, the soft row gives.
        qp.le(vec![(0, -1.0), (1, -1.0)], -3.0, false);
        let failure = qp.solve(None, 50).expect_err("infeasible");
        assert!(failure.status.contains("Infeasible"), "{failure:?}");
        let r = qp.solve(Some((1e3, 1e3)), 50).expect("relaxed");
        assert!(
            (r.x[0] + r.x[1] - 3.0).abs() < 1e-4 && (r.max_violation - 2.0).abs() < 1e-3,
            "{r:?}"
        );
    }

    #[test]
    fn duplicate_entries_are_summed() {
        let a = csc_from_columns(2, &[vec![(1, 1.0), (0, 2.0), (1, 3.0)]]);
        assert_eq!(
            (a.colptr.clone(), a.rowval.clone(), a.nzval.clone()),
            (vec![0, 2], vec![0, 1], vec![2.0, 4.0])
        );
    }
}
