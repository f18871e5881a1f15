//! The order in which components exchange values within one communication step.
//!
//! Gauss-Seidel: a component whose outputs depend directly on a connected input (feedthrough) reads
//! its outputs only after that input's source has been read in the same step. Jacobi: all outputs
//! are read first, then all inputs set (one step of delay through every connection).

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scheme {
    GaussSeidel,
    Jacobi,
}

/// A dependency for ordering: `to` must be read after `from`; `label` names the connection.
#[derive(Debug, Clone)]
pub struct Dependency {
    pub from: usize,
    pub to: usize,
    pub label: String,
}

/// Topological order (stable: the system's own order among independent components), or the
/// variables of an algebraic loop.
pub fn order(count: usize, dependencies: &[Dependency]) -> Result<Vec<usize>, String> {
    let mut indegree = vec![0usize; count];
    for d in dependencies {
        indegree[d.to] += 1;
    }
    let mut done = vec![false; count];
    let mut result = Vec::with_capacity(count);
    while result.len() < count {
        let Some(next) = (0..count).find(|&i| !done[i] && indegree[i] == 0) else {
            return Err(describe_loop(count, dependencies, &done));
        };
        done[next] = true;
        result.push(next);
        for d in dependencies.iter().filter(|d| d.from == next) {
            indegree[d.to] -= 1;
        }
    }
    Ok(result)
}

/// Walk back along dependencies among the unordered components until one repeats.
fn describe_loop(count: usize, dependencies: &[Dependency], done: &[bool]) -> String {
    let start = (0..count).find(|&i| !done[i]).unwrap_or(0);
    let mut path: Vec<&Dependency> = Vec::new();
    let mut seen = vec![usize::MAX; count];
    let mut at = start;
    loop {
        seen[at] = path.len();
        let Some(d) = dependencies.iter().find(|d| d.to == at && !done[d.from]) else {
            break;
        };
        path.push(d);
        at = d.from;
        if seen[at] != usize::MAX {
            let cycle: Vec<String> = path[seen[at]..]
                .iter()
                .rev()
                .map(|d| d.label.clone())
                .collect();
            return format!(
                "algebraic loop through direct feedthrough: {} (break it with --jacobi, or remove a connection)",
                cycle.join(", ")
            );
        }
    }
    "algebraic loop".to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dep(from: usize, to: usize, label: &str) -> Dependency {
        Dependency {
            from,
            to,
            label: label.to_string(),
        }
    }

    #[test]
    fn orders_feedthrough_after_its_sources() {
        assert_eq!(order(2, &[dep(0, 1, "a.y -> b.u")]).unwrap(), vec![0, 1]);
        assert_eq!(order(2, &[dep(1, 0, "b.y -> a.u")]).unwrap(), vec![1, 0]);
        assert_eq!(order(3, &[]).unwrap(), vec![0, 1, 2]);
        assert_eq!(
            order(3, &[dep(2, 0, "c->a"), dep(0, 1, "a->b")]).unwrap(),
            vec![2, 0, 1]
        );
    }

    #[test]
    fn refuses_a_loop_naming_its_connections() {
        let e = order(
            3,
            &[
                dep(0, 1, "a.y -> b.u"),
                dep(1, 2, "b.y -> c.u"),
                dep(2, 1, "c.y -> b.v"),
            ],
        )
        .unwrap_err();
        assert!(
            e.contains("b.y -> c.u") && e.contains("c.y -> b.v") && !e.contains("a.y"),
            "{e}"
        );
    }
}
