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
