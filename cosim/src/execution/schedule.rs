//! Which calls of an exchange may run at once on different lanes: a walk over the calls in their
//! serial order that keeps adding to the current part while the new call commutes with what
//! other lanes already do in it (they touch other members, and no bus value one of them writes
//! is read or written by another). Within a part each lane keeps its calls' order, so running a
//! part's lanes at once gives exactly the serial result.

use std::collections::HashMap;

/// What one call touches: its members, and the bus values it reads and writes as (buffer, index).
#[derive(Debug, Default, Clone)]
pub(super) struct Footprint {
    pub members: Vec<usize>,
    pub reads: Vec<(usize, usize)>,
    pub writes: Vec<(usize, usize)>,
}

#[derive(Debug, Clone, PartialEq)]
pub(super) enum Part {
    /// Calls (by index) for each lane that has any, run at once.
    Together {
        lanes: Vec<usize>,
        calls: Vec<Vec<usize>>,
    },
    /// A call whose members sit on several lanes (an algebraic loop): the master runs it,
    /// handing each of its inner calls to the lane of its member.
    Across(usize),
}

#[derive(Default)]
struct Open {
    calls: Vec<Vec<usize>>,
    written_by: HashMap<(usize, usize), usize>,
    read_by: HashMap<(usize, usize), Vec<usize>>,
}

impl Open {
    fn conflicts(&self, lane: usize, f: &Footprint) -> bool {
        let other = |l: &usize| *l != lane;
        f.reads
            .iter()
            .any(|r| self.written_by.get(r).is_some_and(other))
            || f.writes.iter().any(|w| {
                self.written_by.get(w).is_some_and(other)
                    || self.read_by.get(w).is_some_and(|ls| ls.iter().any(other))
            })
    }

    fn add(&mut self, index: usize, lane: usize, f: &Footprint) {
        self.calls[lane].push(index);
        for &w in &f.writes {
            self.written_by.insert(w, lane);
        }
        for &r in &f.reads {
            let lanes = self.read_by.entry(r).or_default();
            if !lanes.contains(&lane) {
                lanes.push(lane);
            }
        }
    }

    fn close(&mut self, threads: usize, parts: &mut Vec<Part>) {
        let calls = std::mem::replace(&mut self.calls, vec![Vec::new(); threads]);
        self.written_by.clear();
        self.read_by.clear();
        let lanes: Vec<usize> = (0..threads).filter(|&l| !calls[l].is_empty()).collect();
        if !lanes.is_empty() {
            parts.push(Part::Together { lanes, calls });
        }
    }
}

/// The parts of calls `footprints` (in serial order) for members placed on `lane_of`.
pub(super) fn parts(footprints: &[Footprint], lane_of: &[usize], threads: usize) -> Vec<Part> {
    let mut parts = Vec::new();
    let mut open = Open {
        calls: vec![Vec::new(); threads],
        ..Open::default()
    };
    for (index, f) in footprints.iter().enumerate() {
        let mut lanes: Vec<usize> = f.members.iter().map(|&m| lane_of[m]).collect();
        lanes.sort_unstable();
        lanes.dedup();
        match lanes[..] {
            [lane] => {
                if open.conflicts(lane, f) {
                    open.close(threads, &mut parts);
                }
                open.add(index, lane, f);
            }
            _ => {
                open.close(threads, &mut parts);
                parts.push(Part::Across(index));
            }
        }
    }
    open.close(threads, &mut parts);
    parts
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(member: usize, at: usize) -> Footprint {
        Footprint {
            members: vec![member],
            writes: vec![(0, at)],
            ..Footprint::default()
        }
    }

    fn set(member: usize, from: &[usize]) -> Footprint {
        Footprint {
            members: vec![member],
            reads: from.iter().map(|&i| (0, i)).collect(),
            ..Footprint::default()
        }
    }

    #[test]
    fn jacobi_is_every_read_at_once_then_every_set_at_once() {
        // A ring of four, two per lane: reads of all, then sets of all.
        let calls = [
            read(0, 0),
            read(1, 1),
            read(2, 2),
            read(3, 3),
            set(0, &[3]),
            set(1, &[0]),
            set(2, &[1]),
            set(3, &[2]),
        ];
        let p = parts(&calls, &[0, 0, 1, 1], 2);
        assert_eq!(
            p,
            vec![
                Part::Together {
                    lanes: vec![0, 1],
                    calls: vec![vec![0, 1], vec![2, 3]]
                },
                Part::Together {
                    lanes: vec![0, 1],
                    calls: vec![vec![4, 5], vec![6, 7]]
                },
            ]
        );
    }

    #[test]
    fn a_chain_waits_only_where_it_crosses_to_another_lane() {
        // 0 -> 1 -> 2 -> 3 with feedthrough: set, then read, member by member.
        let calls = [
            read(0, 0),
            set(1, &[0]),
            read(1, 1),
            set(2, &[1]),
            read(2, 2),
            set(3, &[2]),
            read(3, 3),
        ];
        let p = parts(&calls, &[0, 0, 1, 1], 2);
        assert_eq!(
            p,
            vec![
                Part::Together {
                    lanes: vec![0],
                    calls: vec![vec![0, 1, 2], vec![]]
                },
                Part::Together {
                    lanes: vec![1],
                    calls: vec![vec![], vec![3, 4, 5, 6]]
                },
            ]
        );
    }

    #[test]
    fn independent_branches_run_at_once_and_a_loop_across_lanes_alone() {
        // Branches 0 -> 1 (lane 0) and 2 -> 3 (lane 1), interleaved in the serial order.
        let calls = [read(0, 0), read(2, 2), set(1, &[0]), set(3, &[2])];
        let p = parts(&calls, &[0, 0, 1, 1], 2);
        assert_eq!(p.len(), 1);
        let mut looped = read(1, 1);
        looped.members.push(2);
        let p = parts(&[read(0, 0), looped, read(3, 3)], &[0, 0, 1, 1], 2);
        assert_eq!(p[1], Part::Across(1));
        assert_eq!(p.len(), 3);
    }
}
