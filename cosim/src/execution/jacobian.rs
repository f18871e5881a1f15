//! The Jacobian of a Model Exchange FMU's state derivatives with respect to its states, for the
//! implicit solver: from the FMU's directional derivatives where it provides them, else from
//! finite differences. Columns whose rows do not overlap in the model structure's dependencies
//! are evaluated together (one directional derivative or one perturbed evaluation per group),
//! so a sparse model costs a few calls however many states it has.

use super::fmu_calls::ModelExchangeCalls;
use crate::system::model_description::ModelDescription;
use anyhow::{Result, bail};

pub(super) struct JacobianPlan {
    n: usize,
    /// (derivative, state) value references, where the FMU gives directional derivatives.
    directional: Option<(Vec<u32>, Vec<u32>)>,
    /// Columns evaluated together: no two of one group have a row in common.
    groups: Vec<Vec<usize>>,
    /// rows[j]: the rows where column j may be nonzero.
    rows: Vec<Vec<usize>>,
    /// Per state, the size below which its finite-difference increment does not shrink.
    typical: Vec<f64>,
    seed: Vec<f64>,
    column: Vec<f64>,
    perturbed: Vec<f64>,
    /// The FMU calls Jacobians took: one per group each.
    pub(super) calls: u64,
}

impl JacobianPlan {
    /// For `n` states; `md`'s states and their dependencies where they describe the FMU's `n`
    /// (FMI 3.0 array states count by element at run time: then every entry may be nonzero).
    pub(super) fn new(md: &ModelDescription, n: usize, directional: bool) -> JacobianPlan {
        let described = md.states.len() == n;
        let rows: Vec<Vec<usize>> = if described {
            let column_of = |variable: usize| md.states.iter().position(|&(x, _)| x == variable);
            let mut rows = vec![Vec::new(); n];
            for (i, deps) in md.state_dependencies.iter().enumerate() {
                match deps {
                    Some(deps) => {
                        for j in deps.iter().filter_map(|&v| column_of(v)) {
                            if !rows[j].contains(&i) {
                                rows[j].push(i);
                            }
                        }
                    }
                    None => (0..n).for_each(|j| rows[j].push(i)),
                }
            }
            rows
        } else {
            vec![(0..n).collect(); n]
        };
        let vr = |i: usize| md.variables[i].value_reference;
        let directional = (described && directional).then(|| {
            (
                md.states.iter().map(|&(_, dx)| vr(dx)).collect(),
                md.states.iter().map(|&(x, _)| vr(x)).collect(),
            )
        });
        JacobianPlan {
            n,
            directional,
            groups: groups(&rows, n),
            rows,
            typical: vec![1.0; n],
            seed: vec![0.0; n],
            column: vec![0.0; n],
            perturbed: vec![0.0; n],
            calls: 0,
        }
    }

    /// How a Jacobian is evaluated, for the run's report.
    pub(super) fn describe(&self) -> &'static str {
        match (self.directional.is_some(), self.groups.len() < self.n) {
            (true, false) => "directional derivatives",
            (true, true) => "directional derivatives, columns grouped by the model structure",
            (false, false) => "finite differences",
            (false, true) => "finite differences, columns grouped by the model structure",
        }
    }

    /// Each state's typical size (atol / rtol: its nominal value at the default tolerances).
    pub(super) fn set_typical(&mut self, typical: Vec<f64>) {
        debug_assert_eq!(typical.len(), self.n);
        self.typical = typical;
    }

    /// df/dx at (`t`, `x`), row-major into `jac`; `fx` = f(t, x), and the FMU's time and states
    /// are `t` and `x` on entry (they are the perturbed ones on return).
    pub(super) fn evaluate<F: ModelExchangeCalls>(
        &mut self,
        fmu: &mut F,
        t: f64,
        x: &[f64],
        fx: &[f64],
        jac: &mut [f64],
    ) -> Result<()> {
        let n = self.n;
        jac.fill(0.0);
        for g in 0..self.groups.len() {
            self.calls += 1;
            let group = &self.groups[g];
            if let Some((unknowns, knowns)) = &self.directional {
                self.seed.fill(0.0);
                for &j in group {
                    self.seed[j] = 1.0;
                }
                fmu.directional_derivative(unknowns, knowns, &self.seed, &mut self.column, t)?;
                for &j in group {
                    for &i in &self.rows[j] {
                        jac[i * n + j] = self.column[i];
                    }
                }
            } else {
                self.perturbed.copy_from_slice(x);
                for &j in group {
                    let delta = f64::EPSILON.sqrt() * x[j].abs().max(self.typical[j]);
                    self.perturbed[j] = x[j] + delta;
                }
                fmu.set_continuous_states(&self.perturbed, t)?;
                fmu.get_derivatives(&mut self.column, t)?;
                for &j in group {
                    // The increment as the floating-point numbers have it.
                    let delta = self.perturbed[j] - x[j];
                    for &i in &self.rows[j] {
                        jac[i * n + j] = (self.column[i] - fx[i]) / delta;
                    }
                }
            }
            if let Some(k) = self.column.iter().position(|v| !v.is_finite()) {
                bail!(
                    "{} ({}): the Jacobian at t = {t} is not finite (row {k}: {})",
                    fmu.name(),
                    fmu.model_identifier(),
                    self.column[k]
                );
            }
        }
        Ok(())
    }
}

/// Columns in groups whose rows do not overlap (greedy, in column order).
fn groups(rows: &[Vec<usize>], n: usize) -> Vec<Vec<usize>> {
    let mut groups: Vec<(Vec<usize>, Vec<bool>)> = Vec::new();
    for (j, column_rows) in rows.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|(_, taken)| column_rows.iter().all(|&i| !taken[i]))
        {
            Some((columns, taken)) => {
                columns.push(j);
                column_rows.iter().for_each(|&i| taken[i] = true);
            }
            None => {
                let mut taken = vec![false; n];
                column_rows.iter().for_each(|&i| taken[i] = true);
                groups.push((vec![j], taken));
            }
        }
    }
    groups.into_iter().map(|(columns, _)| columns).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_without_common_rows_share_a_group() {
        // A tridiagonal pattern of 6: three groups (columns 0 3, 1 4, 2 5), as for any band of 3.
        let n = 6;
        let rows: Vec<Vec<usize>> = (0..n)
            .map(|j: usize| (j.saturating_sub(1)..(j + 2).min(n)).collect())
            .collect();
        assert_eq!(groups(&rows, n), vec![vec![0, 3], vec![1, 4], vec![2, 5]]);
        // Diagonal: one group; dense: one each.
        let diagonal: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
        assert_eq!(groups(&diagonal, n).len(), 1);
        let dense = vec![(0..n).collect::<Vec<_>>(); n];
        assert_eq!(groups(&dense, n).len(), n);
    }
}
