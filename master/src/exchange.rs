//! The values that travel along the connections: the newest value of
//! every connected output (each instance's in one contiguous slice, read
//! straight into by `get_real`), and per instance the value references
//! and buffers of its connected inputs. Built once per run, so a step
//! allocates nothing.
//!
//! An instance is sent only the types of input whose values changed
//! since they were last sent to it (bit for bit): most inputs of a system
//! hold still for many steps (a de-energised coil, a closed section), and
//! an fmi2Set of the values an FMU already holds changes nothing. What
//! else can change an instance's inputs (a restored state, input
//! derivatives, any direct use of the simulator) makes the next
//! [`Exchange::write_inputs`] send everything again
//! ([`Exchange::forget_sent`]).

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
    /// The values the instance was last sent, when `sent_valid`: the
    /// instance holds exactly these.
    sent_real: Vec<f64>,
    sent_int: Vec<i32>,
    sent_bool: Vec<c_int>,
    sent_valid: bool,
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

    /// As [`Self::set`], but only the types whose values differ from the
    /// ones last sent (all of them when those are not known), and
    /// remember what was sent.
    #[inline]
    fn set_changed<S: Simulator>(&mut self, sim: &mut S) -> Result<(), Error> {
        let valid = std::mem::replace(&mut self.sent_valid, false);
        let real_changed = !valid || !same_bits(&self.in_real, &self.sent_real);
        if real_changed && !self.in_real_vr.is_empty() {
            sim.set_real(&self.in_real_vr, &self.in_real)?;
            self.sent_real.copy_from_slice(&self.in_real);
        }
        if (!valid || self.in_int != self.sent_int) && !self.in_int_vr.is_empty() {
            sim.set_integer(&self.in_int_vr, &self.in_int)?;
            self.sent_int.copy_from_slice(&self.in_int);
        }
        if (!valid || self.in_bool != self.sent_bool) && !self.in_bool_vr.is_empty() {
            sim.set_boolean(&self.in_bool_vr, &self.in_bool)?;
            self.sent_bool.copy_from_slice(&self.in_bool);
        }
        // Only a write that went through completely is known to the
        // instance: an error above leaves `sent_valid` false.
        self.sent_valid = true;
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

/// Equal bit for bit: 0.0 and -0.0 differ, a NaN equals the same NaN.
#[inline]
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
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
        for x in &mut ports {
            x.sent_real = x.in_real.clone();
            x.sent_int = x.in_int.clone();
            x.sent_bool = x.in_bool.clone();
        }
        Self {
            ports,
            pools,
            slots,
        }
    }

    /// The next [`Self::write_inputs`] to instance `i` sends every value:
    /// something other than this exchange may have changed its inputs.
    #[inline]
    pub fn forget_sent(&mut self, i: usize) {
        self.ports[i].sent_valid = false;
    }

    /// [`Self::forget_sent`] for every instance.
    pub fn forget_all_sent(&mut self) {
        for x in &mut self.ports {
            x.sent_valid = false;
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
        x.set_changed(sim)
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
        // Input derivatives follow these values: what the instance holds
        // is more than the values, so the next plain write sends again.
        x.sent_valid = false;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulator::in_process::InProcess;

    /// Instance 1 ("b", a lag: variable 0 its input u) fed by output 1 of
    /// instance 0.
    fn b_fed_by_a() -> (Exchange, InProcess) {
        let mut graph = Graph::chain(&["a", "b"]);
        graph.connect_real(0, 1, 1, 0);
        (Exchange::new(&graph), InProcess::lag("b", 0.1, 0.0, 0.0))
    }

    fn input_of(b: &mut InProcess) -> f64 {
        let mut u = [f64::NAN];
        b.get_real(&[0], &mut u).unwrap();
        u[0]
    }

    #[test]
    fn inputs_are_sent_only_when_they_changed_bit_for_bit() {
        let (mut x, mut b) = b_fed_by_a();
        let probe = b.probe();
        // (value in the pool, set_real calls expected after the write)
        let script = [
            (2.0, 1), // nothing sent yet: sent
            (2.0, 1), // held: not sent
            (3.5, 2),
            (0.0, 3),
            (-0.0, 4), // equal as numbers, not as bits: sent
            (-0.0, 4),
        ];
        for (value, sets) in script {
            x.pools.real[0] = value;
            x.write_inputs(1, &mut b).unwrap();
            assert_eq!(probe.calls().real_sets, sets, "after writing {value}");
            assert_eq!(input_of(&mut b).to_bits(), value.to_bits());
        }
    }

    #[test]
    fn a_forgotten_or_derivative_write_makes_the_next_write_send_again() {
        let (mut x, mut b) = b_fed_by_a();
        let probe = b.probe();
        x.pools.real[0] = 1.0;
        x.write_inputs(1, &mut b).unwrap();
        x.forget_sent(1);
        x.write_inputs(1, &mut b).unwrap();
        assert_eq!(probe.calls().real_sets, 2, "after forget_sent");
        x.write_inputs_with(1, &mut b, |p, _, s| p.real[s]).unwrap();
        x.write_inputs(1, &mut b).unwrap();
        assert_eq!(
            probe.calls().real_sets,
            4,
            "after a write that input derivatives may follow"
        );
        x.forget_all_sent();
        x.write_inputs(1, &mut b).unwrap();
        assert_eq!(probe.calls().real_sets, 5, "after forget_all_sent");
    }
}
