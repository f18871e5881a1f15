//! The communication grid: over random start/stop/step triples the last point is the stop time
//! exactly, no step ends past it (computed as an FMU computes t + h), steps are positive, and a
//! grid that divides the interval keeps t_k = t0 + k h with h throughout (today's numbers).

use super::Grid;

/// xorshift64*: deterministic, no dependency.
struct Random(u64);

impl Random {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn check(g: &Grid) {
    assert_eq!(g.time(g.steps), g.stop, "{g:?}");
    for k in 0..g.steps {
        let (t, h) = (g.time(k), g.step(k));
        assert!(h > 0.0, "{g:?} step {k}");
        assert!(
            t + h <= g.stop,
            "{g:?}: step {k} ends at {} > {}",
            t + h,
            g.stop
        );
        assert!(t < g.time(k + 1), "{g:?}: points not increasing at {k}");
        if k + 1 < g.steps {
            assert_eq!(h, g.h);
            assert_eq!(t, g.start + k as f64 * g.h);
        } else {
            // The last step lands on the stop time.
            assert_eq!(t + h, g.stop, "{g:?}");
        }
    }
}

#[test]
fn random_grids_end_exactly_at_the_stop_time() {
    let mut r = Random(0x9e37_79b9_7f4a_7c15);
    for i in 0..20_000 {
        let start = if i % 3 == 0 {
            0.0
        } else {
            (r.next() - 0.5) * 100.0
        };
        let span = 10f64.powf(r.next() * 6.0 - 3.0);
        let stop = start + span;
        let steps = 1 + (r.next() * 2000.0) as usize;
        // Half divide the interval (as users write them), half do not.
        let h = if i % 2 == 0 {
            span / steps as f64
        } else {
            span / (steps as f64 + r.next())
        };
        check(&Grid::new(start, stop, h).unwrap());
    }
}

#[test]
fn the_issues_example_ends_at_the_stop_time() {
    let g = Grid::new(0.0, 0.01, 0.001).unwrap();
    assert_eq!(g.steps, 10);
    assert!(!g.shortened);
    assert_eq!(g.time(9), 0.009000000000000001);
    assert_eq!(g.time(9) + g.step(9), 0.01);
    check(&g);
    let g = Grid::new(0.0, 1.0, 0.3).unwrap();
    assert!(g.shortened);
    assert_eq!(g.steps, 4);
    assert!((g.step(3) - 0.1).abs() < 1e-15);
    // Grids the sphere runs on keep h on every step but the last.
    for (stop, h) in [(120.0, 0.01), (300.0, 0.01), (60.0, 0.001)] {
        let g = Grid::new(0.0, stop, h).unwrap();
        assert!(!g.shortened);
        check(&g);
    }
}

#[test]
fn bad_grids_are_refused() {
    for (a, b, h) in [
        (0.0, 1.0, 0.0),
        (0.0, 1.0, -1.0),
        (1.0, 1.0, 0.1),
        (0.0, f64::NAN, 0.1),
        (0.0, 1.0, f64::INFINITY),
        (0.0, 1e9, 1e-9),
    ] {
        assert!(Grid::new(a, b, h).is_err(), "{a} {b} {h}");
    }
}
