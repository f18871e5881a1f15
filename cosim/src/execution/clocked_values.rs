//! How a slave with clocks passes values: a clocked variable is set or read only while one of
//! its clocks ticks (FMI 3.0, 2.2.9); between ticks its inputs wait for the next tick's exchange and
//! its outputs read as held at their last tick ([`Clocks`](super::clocks::Clocks)).

use anyhow::Result;

/// Values of `vrs` while clocks do not tick: clocked outputs as held at their last tick, the
/// others read.
// Out of line: the per-step path of a slave whose clocks pass everything stays short.
#[inline(never)]
pub(super) fn get_held<T: Clone>(
    vrs: &[u32],
    out: &mut [T],
    held: impl Fn(u32) -> Option<T>,
    mut read: impl FnMut(&[u32], &mut [T]) -> Result<()>,
) -> Result<()> {
    for (vr, o) in vrs.iter().zip(out) {
        match held(*vr) {
            Some(v) => *o = v,
            None => read(std::slice::from_ref(vr), std::slice::from_mut(o))?,
        }
    }
    Ok(())
}

/// Values set between ticks: the clocked ones wait for the next tick's exchange, the others pass.
// Out of line: the per-step path of a slave whose clocks pass everything stays short.
#[inline(never)]
pub(super) fn set_unclocked<T>(
    vrs: &[u32],
    values: &[T],
    held: impl Fn(u32) -> bool,
    mut write: impl FnMut(&[u32], &[T]) -> Result<()>,
) -> Result<()> {
    for (vr, v) in vrs.iter().zip(values) {
        if !held(*vr) {
            write(std::slice::from_ref(vr), std::slice::from_ref(v))?;
        }
    }
    Ok(())
}

/// A slave's value functions over its `fmu` and `clocks: Option<Clocks>` fields: clocked
/// variables pass only while their clocks tick, the others (and all, without clocks or in
/// Initialization Mode) straight through.
macro_rules! clocked_values {
    () => {
        $crate::execution::clocked_values::clocked_values!(before_get);
    };
    // `$prepare(t)`, a method of the slave, runs before every read (Scheduled Execution runs the
    // due partitions there, once their inputs are set).
    (before_get $($prepare:ident)?) => {
        $crate::execution::clocked_values::clocked_values!(get get_real, f64, held_real $(, $prepare)?);
        $crate::execution::clocked_values::clocked_values!(get get_integer, i64, held_integer $(, $prepare)?);
        $crate::execution::clocked_values::clocked_values!(get get_boolean, i32, held_boolean $(, $prepare)?);
        $crate::execution::clocked_values::clocked_values!(get get_string, String, held_string $(, $prepare)?);
        $crate::execution::clocked_values::clocked_values!(set set_real, f64);
        $crate::execution::clocked_values::clocked_values!(set set_integer, i64);
        $crate::execution::clocked_values::clocked_values!(set set_boolean, i32);
        $crate::execution::clocked_values::clocked_values!(set set_string, String);
    };
    (get $name:ident, $t:ty, $held:ident $(, $prepare:ident)?) => {
        #[inline]
        fn $name(&mut self, vrs: &[u32], out: &mut [$t], t: f64) -> anyhow::Result<()> {
            $(self.$prepare(t)?;)?
            match &self.clocks {
                Some(c) if !c.all_pass() => {
                    let fmu = &mut self.fmu;
                    $crate::execution::clocked_values::get_held(
                        vrs,
                        out,
                        |vr| c.$held(vr),
                        |v, o| fmu.$name(v, o, t),
                    )
                }
                _ => self.fmu.$name(vrs, out, t),
            }
        }
    };
    (set $name:ident, $t:ty) => {
        #[inline]
        fn $name(&mut self, vrs: &[u32], values: &[$t], t: f64) -> anyhow::Result<()> {
            match &self.clocks {
                Some(c) if !c.all_pass() => {
                    let fmu = &mut self.fmu;
                    $crate::execution::clocked_values::set_unclocked(
                        vrs,
                        values,
                        |vr| c.holds_input(vr),
                        |v, x| fmu.$name(v, x, t),
                    )
                }
                _ => self.fmu.$name(vrs, values, t),
            }
        }
    };
}
pub(super) use clocked_values;
