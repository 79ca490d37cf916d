//! The values that travel along the connections: the newest value of
//! every connected output (each instance's in one contiguous slice, read
//! straight into by `get_real`), and per instance the value references
//! and buffers of its connected inputs. Built once per run, so a step
//! allocates nothing.

use std::collections::HashMap;
use std::os::raw::c_int;

use crate::graph::{Graph, Port, ValueKind};
use crate::simulator::Simulator;
use crate::Error;

/// The newest value of every connected output. An algorithm may copy it
/// (to iterate or to roll back) and compare it.
#[derive(Debug, Default, Clone, PartialEq)]
pub struct Pools {
    pub real: Vec<f64>,
    pub int: Vec<i32>,
    pub boolean: Vec<c_int>,
}

impl Pools {
    /// Equal bit for bit (NaN equals NaN, 0.0 differs from -0.0): "no
    /// value changed".
    pub fn same_bits(&self, other: &Pools) -> bool {
        self.real.len() == other.real.len()
            && self
                .real
                .iter()
                .zip(&other.real)
                .all(|(a, b)| a.to_bits() == b.to_bits())
            && self.int == other.int
            && self.boolean == other.boolean
    }

    /// The largest absolute difference of the Real outputs.
    pub fn max_real_difference(&self, other: &Pools) -> f64 {
        self.real
            .iter()
            .zip(&other.real)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }
}

/// Inputs and outputs one instance exchanges.
#[derive(Debug, Default)]
struct Ports {
    in_real_vr: Vec<u32>,
    in_real_src: Vec<usize>,
    in_real: Vec<f64>,
    /// `(k, factor, offset)`: Real input k gets `factor · value + offset`
    /// (only the connections with a LinearTransformation, so that the
    /// others pass their value on bit for bit).
    in_real_linear: Vec<(usize, f64, f64)>,
    in_int_vr: Vec<u32>,
    in_int_src: Vec<usize>,
    in_int: Vec<i32>,
    in_bool_vr: Vec<u32>,
    in_bool_src: Vec<usize>,
    in_bool: Vec<c_int>,
    out_real_vr: Vec<u32>,
    out_real_at: usize,
    out_int_vr: Vec<u32>,
    out_int_at: usize,
    out_bool_vr: Vec<u32>,
    out_bool_at: usize,
}

impl Ports {
    /// Set the input buffers in `sim`. A type with no connected input is
    /// no call at all: in a worker process (`--isolate`) even a call with
    /// no values is a round trip through the pipe.
    #[inline]
    fn set<S: Simulator>(&self, sim: &mut S) -> Result<(), Error> {
        if !self.in_real_vr.is_empty() {
            sim.set_real(&self.in_real_vr, &self.in_real)?;
        }
        if !self.in_int_vr.is_empty() {
            sim.set_integer(&self.in_int_vr, &self.in_int)?;
        }
        if !self.in_bool_vr.is_empty() {
            sim.set_boolean(&self.in_bool_vr, &self.in_bool)?;
        }
        Ok(())
    }

    /// Apply the connections' LinearTransformations to the Real inputs.
    #[inline]
    fn transform_reals(&mut self) {
        for &(k, factor, offset) in &self.in_real_linear {
            self.in_real[k] = factor * self.in_real[k] + offset;
        }
    }
}

#[derive(Debug, Default)]
pub struct Exchange {
    ports: Vec<Ports>,
    pub pools: Pools,
    /// Where each connected output is in its pool.
    slots: HashMap<(Port, ValueKind), usize>,
}

impl Exchange {
    pub fn new(graph: &Graph) -> Self {
        let mut ports: Vec<Ports> = graph.nodes.iter().map(|_| Ports::default()).collect();
        let mut pools = Pools::default();
        let mut slots = HashMap::new();
        for (i, x) in ports.iter_mut().enumerate() {
            x.out_real_at = pools.real.len();
            x.out_int_at = pools.int.len();
            x.out_bool_at = pools.boolean.len();
            for c in graph.connections.iter().filter(|c| c.from.instance == i) {
                if slots.contains_key(&(c.from, c.kind)) {
                    continue;
                }
                let vr = c.from.vr;
                let slot = match c.kind {
                    ValueKind::Real => {
                        x.out_real_vr.push(vr);
                        pools.real.push(0.0);
                        pools.real.len() - 1
                    }
                    ValueKind::Integer => {
                        x.out_int_vr.push(vr);
                        pools.int.push(0);
                        pools.int.len() - 1
                    }
                    ValueKind::Boolean => {
                        x.out_bool_vr.push(vr);
                        pools.boolean.push(0);
                        pools.boolean.len() - 1
                    }
                };
                slots.insert((c.from, c.kind), slot);
            }
        }
        for c in &graph.connections {
            let x = &mut ports[c.to.instance];
            let src = slots[&(c.from, c.kind)];
            match c.kind {
                ValueKind::Real => {
                    if let Some(l) = c.linear {
                        x.in_real_linear.push((x.in_real.len(), l.factor, l.offset));
                    }
                    x.in_real_vr.push(c.to.vr);
                    x.in_real_src.push(src);
                    x.in_real.push(0.0);
                }
                ValueKind::Integer => {
                    x.in_int_vr.push(c.to.vr);
                    x.in_int_src.push(src);
                    x.in_int.push(0);
                }
                ValueKind::Boolean => {
                    x.in_bool_vr.push(c.to.vr);
                    x.in_bool_src.push(src);
                    x.in_bool.push(0);
                }
            }
        }
        Self {
            ports,
            pools,
            slots,
        }
    }

    /// Where output `port` of kind `kind` is in its pool, if connected.
    pub fn slot(&self, port: Port, kind: ValueKind) -> Option<usize> {
        self.slots.get(&(port, kind)).copied()
    }

    /// Set the connected inputs of `sim` (instance `i`) from the pools.
    #[inline]
    pub fn write_inputs<S: Simulator>(&mut self, i: usize, sim: &mut S) -> Result<(), Error> {
        let x = &mut self.ports[i];
        let p = &self.pools;
        for (v, &s) in x.in_real.iter_mut().zip(&x.in_real_src) {
            *v = p.real[s];
        }
        x.transform_reals();
        for (v, &s) in x.in_int.iter_mut().zip(&x.in_int_src) {
            *v = p.int[s];
        }
        for (v, &s) in x.in_bool.iter_mut().zip(&x.in_bool_src) {
            *v = p.boolean[s];
        }
        x.set(sim)
    }

    /// As [`Self::write_inputs`], with the value of Real input `k` (in the
    /// order of the graph's connections into instance `i`, fed from pool
    /// slot `slot`) given by `real(pools, k, slot)`.
    pub fn write_inputs_with<S: Simulator>(
        &mut self,
        i: usize,
        sim: &mut S,
        real: impl Fn(&Pools, usize, usize) -> f64,
    ) -> Result<(), Error> {
        let x = &mut self.ports[i];
        let p = &self.pools;
        for (k, (v, &s)) in x.in_real.iter_mut().zip(&x.in_real_src).enumerate() {
            *v = real(p, k, s);
        }
        x.transform_reals();
        for (v, &s) in x.in_int.iter_mut().zip(&x.in_int_src) {
            *v = p.int[s];
        }
        for (v, &s) in x.in_bool.iter_mut().zip(&x.in_bool_src) {
            *v = p.boolean[s];
        }
        x.set(sim)
    }

    /// Read the connected outputs of `sim` (instance `i`) into the pools.
    #[inline]
    pub fn read_outputs<S: Simulator>(&mut self, i: usize, sim: &mut S) -> Result<(), Error> {
        let x = &self.ports[i];
        let p = &mut self.pools;
        if !x.out_real_vr.is_empty() {
            sim.get_real(
                &x.out_real_vr,
                &mut p.real[x.out_real_at..x.out_real_at + x.out_real_vr.len()],
            )?;
        }
        if !x.out_int_vr.is_empty() {
            sim.get_integer(
                &x.out_int_vr,
                &mut p.int[x.out_int_at..x.out_int_at + x.out_int_vr.len()],
            )?;
        }
        if !x.out_bool_vr.is_empty() {
            sim.get_boolean(
                &x.out_bool_vr,
                &mut p.boolean[x.out_bool_at..x.out_bool_at + x.out_bool_vr.len()],
            )?;
        }
        Ok(())
    }
}
