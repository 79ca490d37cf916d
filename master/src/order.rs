//! In which order instances step (Gauss-Seidel), from the direct
//! dependencies that each FMU declares in `ModelStructure/Outputs`. A
//! loop of direct feedthrough is not refused: the algorithms iterate it at
//! each communication point ([`crate::algorithm::Coupling::solve_loop`]).

use crate::wiring::{VarRef, Wiring};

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
