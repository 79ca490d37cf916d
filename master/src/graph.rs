//! The connection graph an execution runs: instances by index, the
//! connections between their variables by value reference, the values to
//! set before initialization and the Gauss-Seidel order. It knows nothing
//! of FMU files: [`Graph::from_wiring`] makes one from a checked system,
//! and tests build one by hand around in-process simulators.

use fmi2::model_description::{Variability, VariableKind};

use crate::system::LinearTransformation;
use crate::wiring::{Typed, Wiring};
use crate::Error;

/// The C type a connection carries (Enumerations travel as Integers;
/// String connections are refused by the wiring).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ValueKind {
    Real,
    Integer,
    Boolean,
}

/// One variable of one instance, by value reference.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Port {
    pub instance: usize,
    pub vr: u32,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub from: Port,
    pub to: Port,
    pub kind: ValueKind,
    /// `a.y -> b.u`, for messages.
    pub label: String,
    /// The input it ends at reaches an output of its instance directly
    /// (declared in the FMU's `ModelStructure`): a new input value changes
    /// that instance's outputs at the same instant.
    pub feeds_through: bool,
    /// The inputs (value references) of the source instance that the
    /// output it starts at depends on directly; `None`: every input (a
    /// graph built by hand, or an FMU that does not say).
    pub source_depends_on: Option<Vec<u32>>,
    /// A Real output of continuous variability: a signal an algorithm may
    /// interpolate or extrapolate over a step (not a sampled, discrete one).
    pub continuous: bool,
    /// The input gets `factor · output + offset` (SSP's
    /// LinearTransformation; Real only).
    pub linear: Option<LinearTransformation>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub name: String,
    /// Steps once every `step_multiple` communication steps.
    pub step_multiple: u32,
    /// The relative tolerance given to `fmi2SetupExperiment` (`None`:
    /// "not defined", the simulator uses its own).
    pub tolerance: Option<f64>,
    /// Its sample instants t0 + k·period, if it declares them: the
    /// `adaptive` algorithm never steps over one.
    pub sample_period: Option<SamplePeriod>,
}

/// Where a component's sample period comes from (the system's
/// `samplePeriod` annotation).
#[derive(Debug, Clone, PartialEq)]
pub enum SamplePeriod {
    /// Seconds, as written.
    Seconds(f64),
    /// The Real parameter holding it, read from the instance after its
    /// initialization (so that a `--set` of it counts).
    Parameter {
        vr: u32,
        /// `instance.variable`, for messages.
        label: String,
    },
}

/// A value set before initialization mode.
#[derive(Debug, Clone, PartialEq)]
pub struct StartValue {
    pub port: Port,
    pub value: Typed,
    /// `instance.variable`, for messages.
    pub label: String,
}

#[derive(Debug, Clone, PartialEq, Default)]
pub struct Graph {
    pub nodes: Vec<Node>,
    pub connections: Vec<Connection>,
    /// In application order.
    pub starts: Vec<StartValue>,
    /// Every instance once: who steps first in Gauss-Seidel and in the
    /// initialization passes.
    pub order: Vec<usize>,
}

impl Graph {
    /// The graph of a checked system; `tolerances[i]` goes to instance i.
    pub fn from_wiring(
        w: &Wiring,
        order: Vec<usize>,
        tolerances: &[Option<f64>],
    ) -> Result<Self, Error> {
        let port = |r: crate::wiring::VarRef| Port {
            instance: r.instance,
            vr: w.var(r).value_reference,
        };
        let connections = w
            .links
            .iter()
            .map(|l| {
                let kind = match l.kind {
                    VariableKind::Real => ValueKind::Real,
                    VariableKind::Integer | VariableKind::Enumeration => ValueKind::Integer,
                    VariableKind::Boolean => ValueKind::Boolean,
                    VariableKind::String => {
                        return Err(Error::system(format!(
                            "connection {}: String connections are not supported",
                            l.label
                        )))
                    }
                };
                Ok(Connection {
                    from: port(l.from),
                    to: port(l.to),
                    kind,
                    label: l.label.clone(),
                    feeds_through: w.nodes[l.to.instance].fmu.input_feeds_through(l.to.index),
                    source_depends_on: w.nodes[l.from.instance]
                        .fmu
                        .direct_dependencies(l.from.index)
                        .map(|inputs| {
                            inputs
                                .iter()
                                .map(|&index| {
                                    w.var(crate::wiring::VarRef {
                                        instance: l.from.instance,
                                        index,
                                    })
                                    .value_reference
                                })
                                .collect()
                        }),
                    continuous: kind == ValueKind::Real
                        && w.var(l.from).variability == Variability::Continuous,
                    linear: l.linear,
                })
            })
            .collect::<Result<_, Error>>()?;
        let graph = Self {
            nodes: w
                .nodes
                .iter()
                .zip(tolerances)
                .map(|(n, &tolerance)| Node {
                    name: n.name.clone(),
                    step_multiple: n.step_multiple,
                    tolerance,
                    sample_period: n.sample_period.clone(),
                })
                .collect(),
            connections,
            starts: w
                .settings
                .iter()
                .map(|s| StartValue {
                    port: port(s.var),
                    value: s.value.clone(),
                    label: w.name(s.var),
                })
                .collect(),
            order,
        };
        graph.check()?;
        Ok(graph)
    }

    /// Instances by name, stepping in declaration order, nothing connected
    /// yet: the short way to build a graph by hand.
    pub fn chain(names: &[&str]) -> Self {
        Self {
            nodes: names
                .iter()
                .map(|n| Node {
                    name: n.to_string(),
                    step_multiple: 1,
                    tolerance: None,
                    sample_period: None,
                })
                .collect(),
            order: (0..names.len()).collect(),
            ..Default::default()
        }
    }

    /// Connect continuous Real output `from_vr` of instance `from` to
    /// input `to_vr` of instance `to` (an input without direct
    /// feedthrough).
    pub fn connect_real(&mut self, from: usize, from_vr: u32, to: usize, to_vr: u32) -> &mut Self {
        self.connect(from, from_vr, to, to_vr, false)
    }

    /// As [`Self::connect_real`], into an input that reaches the outputs
    /// of instance `to` directly.
    pub fn connect_feedthrough(
        &mut self,
        from: usize,
        from_vr: u32,
        to: usize,
        to_vr: u32,
    ) -> &mut Self {
        self.connect(from, from_vr, to, to_vr, true)
    }

    fn connect(
        &mut self,
        from: usize,
        from_vr: u32,
        to: usize,
        to_vr: u32,
        feeds_through: bool,
    ) -> &mut Self {
        let label = format!(
            "{}.{from_vr} -> {}.{to_vr}",
            self.nodes.get(from).map_or("?", |n| n.name.as_str()),
            self.nodes.get(to).map_or("?", |n| n.name.as_str())
        );
        self.connections.push(Connection {
            from: Port {
                instance: from,
                vr: from_vr,
            },
            to: Port {
                instance: to,
                vr: to_vr,
            },
            kind: ValueKind::Real,
            label,
            feeds_through,
            source_depends_on: None,
            continuous: true,
            linear: None,
        });
        self
    }

    /// A cycle of direct feedthrough, as the connections' labels in the
    /// order values travel: instance A's output feeds instance B's input
    /// that reaches B's output directly, which feeds ... A again. Between
    /// variables: a connection's value travels on through its instance
    /// only to the outputs that declare a dependency on the input it ends
    /// at (every output, where the description does not say), so two
    /// instances that each feed through some input are no loop unless
    /// the dependencies close one.
    pub fn algebraic_loop(&self) -> Option<Vec<usize>> {
        // Connection k -> j when j starts at an output that depends on
        // the input k ends at, and j ends at an input that feeds through.
        let next = |k: usize| -> Vec<usize> {
            let c = &self.connections[k];
            self.connections
                .iter()
                .enumerate()
                .filter(|(_, d)| {
                    d.feeds_through
                        && d.from.instance == c.to.instance
                        && d.source_depends_on
                            .as_ref()
                            .is_none_or(|inputs| inputs.contains(&c.to.vr))
                })
                .map(|(j, _)| j)
                .collect()
        };
        // Depth-first search with colours over the connections that feed
        // through; a grey connection reached again closes a cycle.
        let m = self.connections.len();
        let mut colour = vec![0u8; m];
        let mut via = vec![usize::MAX; m];
        for root in (0..m).filter(|&k| self.connections[k].feeds_through) {
            if colour[root] != 0 {
                continue;
            }
            let mut stack = vec![(root, next(root))];
            colour[root] = 1;
            while let Some((node, pending)) = stack.last_mut() {
                let node = *node;
                let Some(j) = pending.pop() else {
                    colour[node] = 2;
                    stack.pop();
                    continue;
                };
                if colour[j] == 1 {
                    // Walk back from `node` to `j` along the connections
                    // that reached each one.
                    let mut cycle = vec![node];
                    let mut at = node;
                    while at != j {
                        at = via[at];
                        cycle.push(at);
                    }
                    cycle.reverse();
                    return Some(cycle);
                }
                if colour[j] == 0 {
                    colour[j] = 1;
                    via[j] = node;
                    stack.push((j, next(j)));
                }
            }
        }
        None
    }

    /// The connections of a loop as `a.y -> b.u, b.y -> a.u`.
    pub fn describe(&self, connections: &[usize]) -> String {
        connections
            .iter()
            .map(|&k| self.connections[k].label.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    }

    pub fn instance(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// Consistency of a graph built by hand: indices in range, the order
    /// a permutation, step multiples >= 1, each input fed once.
    pub fn check(&self) -> Result<(), Error> {
        let n = self.nodes.len();
        let mut seen = vec![false; n];
        for &i in &self.order {
            if i >= n || std::mem::replace(&mut seen[i], true) {
                return Err(Error::system(format!(
                    "execution order {:?}: not a permutation of the {n} instances",
                    self.order
                )));
            }
        }
        if self.order.len() != n {
            return Err(Error::system(format!(
                "execution order {:?}: not a permutation of the {n} instances",
                self.order
            )));
        }
        for node in &self.nodes {
            if node.step_multiple == 0 {
                return Err(Error::system(format!(
                    "instance {}: step multiple must be >= 1",
                    node.name
                )));
            }
        }
        for (k, c) in self.connections.iter().enumerate() {
            if c.from.instance >= n || c.to.instance >= n {
                return Err(Error::system(format!(
                    "connection {}: instance index out of range ({n} instances)",
                    c.label
                )));
            }
            if let Some(other) = self.connections[..k]
                .iter()
                .find(|o| o.to == c.to && o.kind == c.kind)
            {
                return Err(Error::system(format!(
                    "connection {}: its input is fed by {} too",
                    c.label, other.label
                )));
            }
        }
        for s in &self.starts {
            if s.port.instance >= n {
                return Err(Error::system(format!(
                    "start value of {}: instance index out of range ({n} instances)",
                    s.label
                )));
            }
        }
        Ok(())
    }
}
