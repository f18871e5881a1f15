//! FMI 3.0 value references. FMI 2.0 numbers each type apart (Real 0.., Integer 0..); FMI 3.0
//! wants one number per variable. Derived from the variable table, never written by hand:
//! Float64 variables keep their FMI 2.0 value references, Int32 ones follow them, then come the
//! independent variable `time`, the event indicators (variables of their own in FMI 3.0) and
//! the sample clock, if the model has one.

use crate::variables::Type;
use crate::{ModelInfo, Variable};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct References {
    real: u32,
    integer: u32,
    indicators: u32,
    clock: bool,
}

/// What an FMI 3.0 value reference names.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Named {
    /// A Real variable, by its FMI 2.0 value reference.
    Real(u32),
    /// An Integer variable, by its FMI 2.0 value reference.
    Integer(u32),
    Time,
    /// Event indicator `i` (0-based).
    Indicator(usize),
    Clock,
    Nothing,
}

impl References {
    pub fn of(info: &ModelInfo) -> References {
        let count = |t: Type| {
            info.variables
                .iter()
                .filter(|v| v.value_type() == t)
                .count()
        };
        References::from_counts(
            count(Type::Real),
            count(Type::Integer),
            info.event_indicators,
        )
        .with_clock(info.sample_clock.is_some())
    }

    /// From the counts of a checked layout (whose value references are dense per type).
    pub fn from_counts(real: usize, integer: usize, indicators: usize) -> References {
        References {
            real: real as u32,
            integer: integer as u32,
            indicators: indicators as u32,
            clock: false,
        }
    }

    pub fn with_clock(mut self, clock: bool) -> References {
        self.clock = clock;
        self
    }

    pub fn of_variable(&self, v: &Variable) -> u32 {
        match v.value_type() {
            Type::Real => v.value_reference,
            Type::Integer => self.real + v.value_reference,
        }
    }

    pub fn time(&self) -> u32 {
        self.real + self.integer
    }

    pub fn indicator(&self, i: usize) -> u32 {
        self.time() + 1 + i as u32
    }

    /// The sample clock's value reference (meaningful when the model has one).
    pub fn clock(&self) -> u32 {
        self.indicator(self.indicators as usize)
    }

    /// Every value reference at or above this one is not a Real variable.
    pub fn first_not_real(&self) -> u32 {
        self.real
    }

    pub fn name(&self, vr: u32) -> Named {
        if vr < self.real {
            Named::Real(vr)
        } else if vr < self.time() {
            Named::Integer(vr - self.real)
        } else if vr == self.time() {
            Named::Time
        } else if vr - self.time() - 1 < self.indicators {
            Named::Indicator((vr - self.time() - 1) as usize)
        } else if self.clock && vr == self.clock() {
            Named::Clock
        } else {
            Named::Nothing
        }
    }

    /// The FMI 2.0 value reference of an Int32 variable.
    pub fn integer(&self, vr: u32) -> Option<u32> {
        match self.name(vr) {
            Named::Integer(i) => Some(i),
            _ => None,
        }
    }
}
