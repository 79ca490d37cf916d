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
            continuous: true,
            linear: None,
        });
        self
    }

    /// A cycle of direct feedthrough, as the connections' labels in the
    /// order values travel: instance A's output feeds instance B's input
    /// that reaches B's outputs directly, one of which feeds ... A again.
    /// At instance level (an input that feeds through is taken to reach
    /// every output of its instance): a cycle found that way that does not
    /// exist between the variables only costs one more pass that changes
    /// nothing.
    pub fn algebraic_loop(&self) -> Option<Vec<usize>> {
        let n = self.nodes.len();
        // Instance a -> b when a connection from a ends at an input of b
        // that feeds through.
        let edges = |a: usize| {
            self.connections
                .iter()
                .enumerate()
                .filter(move |(_, c)| c.from.instance == a && c.feeds_through)
        };
        // Depth-first search with colours; a grey instance reached again
        // closes a cycle.
        let mut colour = vec![0u8; n];
        let mut via = vec![usize::MAX; n];
        for root in 0..n {
            if colour[root] != 0 {
                continue;
            }
            let mut stack = vec![(root, edges(root).map(|(k, _)| k).collect::<Vec<_>>())];
            colour[root] = 1;
            while let Some((node, pending)) = stack.last_mut() {
                let node = *node;
                let Some(k) = pending.pop() else {
                    colour[node] = 2;
                    stack.pop();
                    continue;
                };
                let m = self.connections[k].to.instance;
                if colour[m] == 1 {
                    // Walk back from `node` to `m` along the connections
                    // that reached each instance.
                    let mut cycle = vec![k];
                    let mut at = node;
                    while at != m {
                        let c = via[at];
                        cycle.push(c);
                        at = self.connections[c].from.instance;
                    }
                    cycle.reverse();
                    return Some(cycle);
                }
                if colour[m] == 0 {
                    colour[m] = 1;
                    via[m] = k;
                    stack.push((m, edges(m).map(|(k, _)| k).collect()));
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
