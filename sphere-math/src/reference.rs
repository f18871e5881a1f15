//! The built-in reference trajectories (SPEC section 4). Both are exact solutions of the
//! kinematics, so their feed-forward drives the plant along them open loop.

use crate::kinematics::{Actuation, Tracked};
use std::f64::consts::FRAC_PI_2;

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trajectory {
    /// Straight line through (x0, y0) with the given heading (rad) and speed (m/s).
    Line {
        x0: f64,
        y0: f64,
        heading: f64,
        speed: f64,
    },
    /// Circle about (cx, cy) of radius `radius`, angular rate `rate` (>0 counter-clockwise),
    /// starting at angle `phase`.
    Circle {
        cx: f64,
        cy: f64,
        radius: f64,
        rate: f64,
        phase: f64,
    },
}

/// The desired tracked states and their derivative at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Desired {
    pub q: Tracked,
    pub q_dot: Tracked,
}

fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Trajectory {
    pub fn at(&self, t: f64, sphere_radius: f64) -> Desired {
        Reference::new(*self, sphere_radius).at(t)
    }

    /// The actuation that realises the trajectory exactly.
    pub fn feed_forward(&self, sphere_radius: f64) -> Actuation {
        match *self {
            Trajectory::Line { speed, .. } => Actuation::new(speed / sphere_radius, 0.0),
            Trajectory::Circle { radius, rate, .. } => {
                let beta = libm::atan(sphere_radius / radius);
                Actuation::new(radius * rate.abs() / (sphere_radius * libm::cos(beta)), 0.0)
            }
        }
    }

    /// Distance from (x, y) to the path curve.
    pub fn path_distance(&self, x: f64, y: f64) -> f64 {
        match *self {
            Trajectory::Line {
                x0, y0, heading, ..
            } => {
                let (s, c) = crate::trig::sin_cos(heading);
                ((x - x0) * s - (y - y0) * c).abs()
            }
            Trajectory::Circle { cx, cy, radius, .. } => {
                (libm::hypot(x - cx, y - cy) - radius).abs()
            }
        }
    }
}

/// A trajectory for one sphere radius, with what does not change in time (the line's heading
/// sin/cos, the circle's lean) worked out once: `at` runs at every controller sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    trajectory: Trajectory,
    /// (sin, cos) of the line's heading.
    heading: (f64, f64),
    /// The circle's constant lean, atan(R / radius) with the sign of the rate.
    lean: f64,
}

impl Reference {
    pub fn new(trajectory: Trajectory, sphere_radius: f64) -> Reference {
        let (heading, lean) = match trajectory {
            Trajectory::Line { heading, .. } => (crate::trig::sin_cos(heading), 0.0),
            Trajectory::Circle { radius, rate, .. } => {
                ((0.0, 1.0), sign(rate) * libm::atan(sphere_radius / radius))
            }
        };
        Reference {
            trajectory,
            heading,
            lean,
        }
    }

    pub fn at(&self, t: f64) -> Desired {
        match self.trajectory {
            Trajectory::Line {
                x0,
                y0,
                heading,
                speed,
            } => {
                let (s, c) = self.heading;
                Desired {
                    q: Tracked::new(
                        x0 + speed * t * c,
                        y0 + speed * t * s,
                        heading + FRAC_PI_2,
                        0.0,
                    ),
                    q_dot: Tracked::new(speed * c, speed * s, 0.0, 0.0),
                }
            }
            Trajectory::Circle {
                cx,
                cy,
                radius,
                rate,
                phase,
            } => {
                let th = phase + rate * t;
                let (s, c) = crate::trig::sin_cos(th);
                let sg = sign(rate);
                Desired {
                    q: Tracked::new(
                        cx + radius * c,
                        cy + radius * s,
                        th + FRAC_PI_2 + sg * FRAC_PI_2,
                        self.lean,
                    ),
                    q_dot: Tracked::new(-radius * rate * s, radius * rate * c, rate, 0.0),
                }
            }
        }
    }
}
