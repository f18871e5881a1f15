//! The values exchanged at each communication point: one flat buffer holding every value read
//! (the bus), and the list of fmi2GetReal/fmi2SetReal calls in the scheme's order, worked out
//! once so that a step is a walk over preallocated buffers.

use super::slave::{Slave, check};
use crate::algorithm::Scheme;
use anyhow::Result;
use fmi::fmi2::instance::Common;

/// One connection, resolved: `slaves[src].read_vrs[slot]` feeds input `vr` of `dst`.
pub(super) struct Link {
    pub src: usize,
    pub slot: usize,
    pub dst: usize,
    pub vr: u32,
}

enum Call {
    /// fmi2GetReal of `slave`'s read variables into `bus[start..start + vrs.len()]`.
    Read {
        slave: usize,
        vrs: Vec<u32>,
        start: usize,
    },
    /// fmi2SetReal of inputs of `slave`, `values[j]` copied from `bus[sources[j]]` first.
    Set {
        slave: usize,
        vrs: Vec<u32>,
        values: Vec<f64>,
        sources: Vec<usize>,
    },
}

pub(super) struct Exchange {
    bus: Vec<f64>,
    /// Where each slave's read variables start in the bus.
    offsets: Vec<usize>,
    calls: Vec<Call>,
}

impl Exchange {
    /// Gauss-Seidel: in `order`, each FMU gets the inputs whose sources were read before it, then
    /// is read; the remaining inputs are set after all reads. Jacobi: all reads, then all sets.
    pub(super) fn new(slaves: &[Slave], links: &[Link], order: &[usize], scheme: Scheme) -> Self {
        let mut offsets = Vec::with_capacity(slaves.len());
        let mut total = 0;
        for s in slaves {
            offsets.push(total);
            total += s.read_vrs.len();
        }
        let position = |c: usize| order.iter().position(|&o| o == c).expect("ordered");
        let early = |l: &Link| scheme == Scheme::GaussSeidel && position(l.src) < position(l.dst);
        let set = |slave: usize, early_ones: bool| {
            let chosen: Vec<&Link> = links
                .iter()
                .filter(|l| l.dst == slave && early(l) == early_ones)
                .collect();
            (!chosen.is_empty()).then(|| Call::Set {
                slave,
                vrs: chosen.iter().map(|l| l.vr).collect(),
                values: vec![0.0; chosen.len()],
                sources: chosen.iter().map(|l| offsets[l.src] + l.slot).collect(),
            })
        };
        let read = |slave: usize| {
            let vrs = slaves[slave].read_vrs.clone();
            (!vrs.is_empty()).then(|| Call::Read {
                slave,
                vrs,
                start: offsets[slave],
            })
        };
        let mut calls = Vec::new();
        for &i in order {
            calls.extend(set(i, true));
            calls.extend(read(i));
        }
        for i in 0..slaves.len() {
            calls.extend(set(i, false));
        }
        Exchange {
            bus: vec![0.0; total],
            offsets,
            calls,
        }
    }

    /// The bus position of `slaves[slave].read_vrs[slot]`.
    pub(super) fn index(&self, slave: usize, slot: usize) -> usize {
        self.offsets[slave] + slot
    }

    pub(super) fn value(&self, index: usize) -> f64 {
        self.bus[index]
    }

    pub(super) fn run(&mut self, slaves: &mut [Slave], time: f64) -> Result<()> {
        let bus = &mut self.bus;
        for call in &mut self.calls {
            match call {
                Call::Read { slave, vrs, start } => {
                    let s = &mut slaves[*slave];
                    let out = &mut bus[*start..*start + vrs.len()];
                    let result = s.instance.get_real(vrs, out);
                    check(s, "fmi2GetReal", time, result)?;
                }
                Call::Set {
                    slave,
                    vrs,
                    values,
                    sources,
                } => {
                    for (v, &i) in values.iter_mut().zip(sources.iter()) {
                        *v = bus[i];
                    }
                    let s = &mut slaves[*slave];
                    let result = s.instance.set_real(vrs, values);
                    check(s, "fmi2SetReal", time, result)?;
                }
            }
        }
        Ok(())
    }
}
