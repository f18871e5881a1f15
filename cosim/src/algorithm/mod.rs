//! The order in which components exchange values within one communication step.
//!
//! Gauss-Seidel: a component whose outputs depend directly on a connected input (feedthrough) reads
//! its outputs only after that input's source has been read in the same step. Components whose
//! feedthrough forms a cycle (an algebraic loop, declared or assumed because `dependencies` is
//! missing) are one stage, solved by fixed-point iteration. Jacobi: all outputs are read first,
//! then all inputs set (one step of delay through every connection).

pub mod ecco;

/// How the communication step is chosen: one size throughout, or ECCO's energy-residual control.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Algorithm {
    FixedStep,
    Ecco(ecco::EccoParameters),
}

/// `--algorithm`: the step-size rule a run asks for (its settings come from the system or the
/// run's options).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AlgorithmKind {
    FixedStep,
    Ecco,
}

impl std::str::FromStr for AlgorithmKind {
    type Err = String;
    fn from_str(s: &str) -> Result<AlgorithmKind, String> {
        match s.to_ascii_lowercase().as_str() {
            "fixed-step" | "fixedstep" | "fixed" => Ok(AlgorithmKind::FixedStep),
            "ecco" => Ok(AlgorithmKind::Ecco),
            _ => Err(format!("`{s}` is not an algorithm: use fixed-step or ecco")),
        }
    }
}

/// How the FMUs of one communication step are ordered.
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

/// The strongly connected components of the dependency graph in a topological order, each a
/// list of components; a stage with more than one member, or one that feeds itself, is a loop.
/// Stable: among independent stages the system's own order is kept, and members are listed in it.
pub fn stages(count: usize, dependencies: &[Dependency]) -> Vec<Vec<usize>> {
    // Reachability by repeated search: systems have a handful of FMUs.
    let mut reach = vec![vec![false; count]; count];
    for (start, row) in reach.iter_mut().enumerate() {
        let mut stack = vec![start];
        while let Some(at) = stack.pop() {
            for d in dependencies.iter().filter(|d| d.from == at) {
                if !row[d.to] {
                    row[d.to] = true;
                    stack.push(d.to);
                }
            }
        }
    }
    let mut group = vec![usize::MAX; count];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in 0..count {
        if group[i] != usize::MAX {
            continue;
        }
        let members: Vec<usize> = (0..count)
            .filter(|&j| j == i || (reach[i][j] && reach[j][i]))
            .collect();
        for &m in &members {
            group[m] = groups.len();
        }
        groups.push(members);
    }
    // Kahn's algorithm over the groups, always taking the first ready one.
    let n = groups.len();
    let mut indegree = vec![0usize; n];
    let mut edges = vec![Vec::new(); n];
    for d in dependencies {
        let (a, b) = (group[d.from], group[d.to]);
        if a != b && !edges[a].contains(&b) {
            edges[a].push(b);
            indegree[b] += 1;
        }
    }
    let mut done = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while let Some(next) = (0..n).find(|&g| !done[g] && indegree[g] == 0) {
        done[next] = true;
        for &b in &edges[next] {
            indegree[b] -= 1;
        }
        order.push(groups[next].clone());
    }
    order
}

/// Is this stage an algebraic loop (several members, or one feeding itself)?
pub fn is_loop(stage: &[usize], dependencies: &[Dependency]) -> bool {
    stage.len() > 1
        || dependencies
            .iter()
            .any(|d| d.from == stage[0] && d.to == stage[0])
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
        let one = |v: Vec<usize>| v.into_iter().map(|i| vec![i]).collect::<Vec<_>>();
        assert_eq!(stages(2, &[dep(0, 1, "a.y -> b.u")]), one(vec![0, 1]));
        assert_eq!(stages(2, &[dep(1, 0, "b.y -> a.u")]), one(vec![1, 0]));
        assert_eq!(stages(3, &[]), one(vec![0, 1, 2]));
        assert_eq!(
            stages(3, &[dep(2, 0, "c->a"), dep(0, 1, "a->b")]),
            one(vec![2, 0, 1])
        );
    }

    #[test]
    fn groups_a_loop_into_one_stage_in_order() {
        let deps = [
            dep(0, 1, "a.y -> b.u"),
            dep(1, 2, "b.y -> c.u"),
            dep(2, 1, "c.y -> b.v"),
            dep(2, 3, "c.z -> d.u"),
        ];
        let s = stages(4, &deps);
        assert_eq!(s, vec![vec![0], vec![1, 2], vec![3]]);
        assert!(is_loop(&s[1], &deps) && !is_loop(&s[0], &deps));
        let own = [dep(0, 0, "a.y -> a.u")];
        assert!(is_loop(&stages(1, &own)[0], &own));
    }
}
