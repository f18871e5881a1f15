/// The current value of every variable, indexed by value reference within each type.
#[derive(Debug, Clone, PartialEq)]
pub struct Values {
    pub real: Vec<f64>,
    pub integer: Vec<i32>,
}

impl Values {
    #[inline]
    pub fn r(&self, vr: u32) -> f64 {
        self.real[vr as usize]
    }

    #[inline]
    pub fn set_r(&mut self, vr: u32, value: f64) {
        self.real[vr as usize] = value;
    }

    /// Consecutive values from `first` on.
    #[inline]
    pub fn set_block(&mut self, first: u32, values: &[f64]) {
        let first = first as usize;
        self.real[first..first + values.len()].copy_from_slice(values);
    }

    #[inline]
    pub fn i(&self, vr: u32) -> i32 {
        self.integer[vr as usize]
    }
}

/// True when no value is infinite or NaN, without a branch per value and without a chain of
/// floating-point additions (a sum `v * 0` over the values costs an addition's latency per value):
/// each value's test is independent, and combining them is one integer `and`.
#[inline]
pub fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |ok, v| ok & v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::all_finite;

    #[test]
    fn all_finite_spots_each_kind_of_non_finite_value() {
        assert!(all_finite(&[]));
        assert!(all_finite(&[
            0.0,
            -0.0,
            f64::MAX,
            -f64::MAX,
            f64::MIN_POSITIVE,
            1e-320
        ]));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            assert!(!all_finite(&[1.0, bad, 2.0]), "{bad}");
        }
    }
}
