//! In which order instances step (Gauss-Seidel), and the check for
//! algebraic loops, both from the direct dependencies that each FMU
//! declares in `ModelStructure/Outputs`.

use crate::wiring::{VarRef, Wiring};
use crate::Error;

/// Refuse a loop of direct feedthrough: a cycle output -> input (a
/// connection) -> output (the FMU's declared direct dependency) -> ...
/// Neither algorithm iterates, so such a loop has no consistent solution
/// at a communication point.
pub fn check_algebraic_loops(w: &Wiring) -> Result<(), Error> {
    // Nodes: connections (each ends at one input); edge c1 -> c2 when the
    // output c2 starts from depends directly on the input c1 ends at.
    let n = w.links.len();
    let next: Vec<Vec<usize>> = (0..n)
        .map(|a| {
            let input = w.links[a].to;
            (0..n)
                .filter(|&b| {
                    let out = w.links[b].from;
                    out.instance == input.instance
                        && w.nodes[out.instance]
                            .fmu
                            .direct_dependencies(out.index)
                            .is_some_and(|d| d.contains(&input.index))
                })
                .collect()
        })
        .collect();
    // Iterative DFS with colours; a grey node reached again closes a cycle.
    let mut colour = vec![0u8; n];
    let mut parent = vec![usize::MAX; n];
    for root in 0..n {
        if colour[root] != 0 {
            continue;
        }
        let mut stack = vec![(root, 0usize)];
        colour[root] = 1;
        while let Some(&mut (node, ref mut child)) = stack.last_mut() {
            if *child < next[node].len() {
                let m = next[node][*child];
                *child += 1;
                if colour[m] == 1 {
                    let mut cycle = vec![m];
                    let mut k = node;
                    while k != m {
                        cycle.push(k);
                        k = parent[k];
                    }
                    cycle.reverse();
                    return Err(loop_error(w, &cycle));
                }
                if colour[m] == 0 {
                    colour[m] = 1;
                    parent[m] = node;
                    stack.push((m, 0));
                }
            } else {
                colour[node] = 2;
                stack.pop();
            }
        }
    }
    Ok(())
}

fn loop_error(w: &Wiring, cycle: &[usize]) -> Error {
    // cycle = [c_m, ..., c_node] in order; describe each connection and
    // the feedthrough that leads to the next one.
    let mut parts = Vec::new();
    for (i, &c) in cycle.iter().enumerate() {
        let link = &w.links[c];
        let next = &w.links[cycle[(i + 1) % cycle.len()]];
        parts.push(format!(
            "{} (and {} depends directly on {})",
            link.label,
            w.name(next.from),
            w.name(link.to)
        ));
    }
    Error::system(format!(
        "algebraic loop of direct feedthrough: {}; neither gauss-seidel nor jacobi iterates, so the loop is refused: \
         break it with a component without direct feedthrough",
        parts.join(", then ")
    ))
}

/// Does the connection into `to` feed through to an output of its
/// instance (so its source must step first for consistent values)?
fn strict(w: &Wiring, to: VarRef) -> bool {
    w.nodes[to.instance].fmu.input_feeds_through(to.index)
}

/// The Gauss-Seidel order: sources before the instances they feed, cycles
/// broken at an instance whose inputs from the cycle do not feed through
/// (declaration order decides between equals). Returns the order and
/// warnings for feedthrough that the order cannot respect.
pub fn gauss_seidel_order(w: &Wiring) -> (Vec<usize>, Vec<String>) {
    let n = w.nodes.len();
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut warnings = Vec::new();
    // Incoming connections from other, not yet placed instances.
    let blocking = |placed: &[bool], i: usize, only_strict: bool| {
        w.links.iter().any(|l| {
            l.to.instance == i
                && l.from.instance != i
                && !placed[l.from.instance]
                && (!only_strict || strict(w, l.to))
        })
    };
    while order.len() < n {
        let free = (0..n).find(|&i| !placed[i] && !blocking(&placed, i, false));
        let pick = free.or_else(|| (0..n).find(|&i| !placed[i] && !blocking(&placed, i, true))).unwrap_or_else(|| {
            let i = (0..n).find(|&i| !placed[i]).expect("some instance is left");
            for l in w.links.iter().filter(|l| l.to.instance == i && !placed[l.from.instance] && strict(w, l.to)) {
                warnings.push(format!(
                    "gauss-seidel order: {} gets the value of the previous communication point although {} feeds through",
                    l.label,
                    w.name(l.to)
                ));
            }
            i
        });
        placed[pick] = true;
        order.push(pick);
    }
    (order, warnings)
}
