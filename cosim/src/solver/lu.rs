//! The LU factorization with partial pivoting that the implicit solver's Newton iteration solves
//! with: the iteration matrix I - c J of a Model Exchange FMU, factorized again only when the step
//! size or the Jacobian changes. The matrix comes dense, but a model's Jacobian is mostly zeros
//! where its states are many (a discretized pipe or wall couples each state to its neighbours):
//! the elimination updates only the pivot row's nonzero columns, and the factors are kept as
//! sparse rows, so a banded matrix costs about n times its band squared instead of n^3/3, and a
//! solve its nonzeros. There is no fill-reducing ordering: a matrix whose elimination fills in
//! (random sparsity) costs what a dense one does. The arithmetic is that of the dense elimination:
//! only products with an exact zero are skipped.

/// Sparse rows: row `i` is `entries[starts[i]..starts[i + 1]]`, as (column, value).
#[derive(Debug, Clone, Default)]
struct Rows {
    starts: Vec<usize>,
    entries: Vec<(usize, f64)>,
}

impl Rows {
    fn row(&self, i: usize) -> &[(usize, f64)] {
        &self.entries[self.starts[i]..self.starts[i + 1]]
    }
}

/// `A = P L U` of a square matrix.
#[derive(Debug, Clone, Default)]
pub struct Lu {
    /// L below the diagonal (unit diagonal implied).
    lower: Rows,
    /// U above the diagonal.
    upper: Rows,
    diagonal: Vec<f64>,
    /// Row `i` of the factorization is row `pivots[i]` of A.
    pivots: Vec<usize>,
}

impl Lu {
    /// The factorization of the `n` x `n` row-major matrix `a` (consumed), or `None` where a pivot
    /// is zero or not finite (the matrix is singular to working precision).
    pub fn factorize(n: usize, mut a: Vec<f64>) -> Option<Lu> {
        debug_assert_eq!(a.len(), n * n);
        if a.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut pivots: Vec<usize> = (0..n).collect();
        let mut columns = Vec::with_capacity(n);
        for k in 0..n {
            let (p, largest) = (k..n)
                .map(|i| (i, a[i * n + k].abs()))
                .fold((k, -1.0), |best, c| if c.1 > best.1 { c } else { best });
            // Entries are finite (checked above): no pivot is zero only where the column is.
            if largest <= 0.0 {
                return None;
            }
            if p != k {
                for j in 0..n {
                    a.swap(k * n + j, p * n + j);
                }
                pivots.swap(k, p);
            }
            let pivot = a[k * n + k];
            columns.clear();
            columns.extend((k + 1..n).filter(|&j| a[k * n + j] != 0.0));
            // A pivot row mostly filled in (a dense matrix, or fill-in) is swept whole, which
            // vectorizes; a sparse one by its nonzero columns.
            let whole = 2 * columns.len() > n - k - 1;
            let (above, below) = a.split_at_mut((k + 1) * n);
            let pivot_row = &above[k * n..];
            for row in below.chunks_exact_mut(n) {
                let l = row[k] / pivot;
                row[k] = l;
                if l == 0.0 {
                    continue;
                }
                if whole {
                    for (x, &u) in row[k + 1..].iter_mut().zip(&pivot_row[k + 1..]) {
                        *x -= l * u;
                    }
                } else {
                    for &j in &columns {
                        row[j] -= l * pivot_row[j];
                    }
                }
            }
        }
        let mut lu = Lu {
            pivots,
            ..Lu::default()
        };
        for (i, row) in a.chunks_exact(n.max(1)).take(n).enumerate() {
            let nonzero = |range: std::ops::Range<usize>| {
                range
                    .filter(|&j| row[j] != 0.0)
                    .map(|j| (j, row[j]))
                    .collect::<Vec<_>>()
            };
            lu.lower.starts.push(lu.lower.entries.len());
            lu.lower.entries.extend(nonzero(0..i));
            lu.upper.starts.push(lu.upper.entries.len());
            lu.upper.entries.extend(nonzero(i + 1..n));
            lu.diagonal.push(row[i]);
        }
        lu.lower.starts.push(lu.lower.entries.len());
        lu.upper.starts.push(lu.upper.entries.len());
        Some(lu)
    }

    /// `x` = A^-1 `b`, with `x` as scratch of the same length.
    pub fn solve(&self, b: &[f64], x: &mut [f64]) {
        let n = self.diagonal.len();
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = b[self.pivots[i]];
        }
        for i in 0..n {
            let s: f64 = self.lower.row(i).iter().map(|&(j, l)| l * x[j]).sum();
            x[i] -= s;
        }
        for i in (0..n).rev() {
            let s: f64 = self.upper.row(i).iter().map(|&(j, u)| u * x[j]).sum();
            x[i] = (x[i] - s) / self.diagonal[i];
        }
    }

    /// The nonzeros of L and U (with the diagonal): what a solve costs.
    pub fn nonzeros(&self) -> usize {
        self.lower.entries.len() + self.upper.entries.len() + self.diagonal.len()
    }
}

#[cfg(test)]
mod tests;
