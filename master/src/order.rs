//! In which order instances step (Gauss-Seidel), from the direct
//! dependencies that each FMU declares in `ModelStructure/Outputs` and
//! the sample periods the system declares; and in which order a
//! feedthrough pass visits them. A loop of direct feedthrough is not
//! refused: the algorithms iterate it at each communication point
//! ([`crate::algorithm::Coupling::solve_loop`]).

use crate::graph::Graph;
use crate::wiring::Wiring;

/// A connection as the order sees it.
#[derive(Debug, Clone)]
pub struct OrderLink {
    pub from: usize,
    pub to: usize,
    /// The input it ends at reaches an output of its instance directly.
    pub feeds_through: bool,
    /// `a.y -> b.u` and `b.u`, for warnings.
    pub label: String,
    pub input: String,
}

/// The Gauss-Seidel order of a checked system (see [`order_of`]).
pub fn gauss_seidel_order(w: &Wiring) -> (Vec<usize>, Vec<String>) {
    let links: Vec<OrderLink> = w
        .links
        .iter()
        .map(|l| OrderLink {
            from: l.from.instance,
            to: l.to.instance,
            feeds_through: w.nodes[l.to.instance].fmu.input_feeds_through(l.to.index),
            label: l.label.clone(),
            input: w.name(l.to),
        })
        .collect();
    let sampled: Vec<bool> = w.nodes.iter().map(|n| n.sample_period.is_some()).collect();
    order_of(&links, &sampled)
}

/// The Gauss-Seidel order: sources before the instances they feed; a
/// cycle is broken first at a sampled instance (one with a declared
/// sample period), else at an instance whose inputs from the cycle do not
/// feed through (declaration order decides between equals). Returns the
/// order and warnings for feedthrough that the order cannot respect.
///
/// Why a sampled instance first: it reads its inputs at its sample
/// instants, the communication points. Stepped first, it gets every input
/// at the step's start t, when no instance has moved past t; stepped after
/// an instance it reads from, it would sample at t a value of t + h. Its
/// declared feedthrough (its outputs answer an input set at a sample
/// instant) does not change that: those values at t are final before
/// anything steps.
pub fn order_of(links: &[OrderLink], sampled: &[bool]) -> (Vec<usize>, Vec<String>) {
    let n = sampled.len();
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    let mut warnings = Vec::new();
    // Incoming connections from other, not yet placed instances.
    let blocking = |placed: &[bool], i: usize, only_strict: bool| {
        links.iter().any(|l| {
            l.to == i && l.from != i && !placed[l.from] && (!only_strict || l.feeds_through)
        })
    };
    while order.len() < n {
        let unplaced = |i: &usize| !placed[*i];
        let pick = (0..n)
            .filter(unplaced)
            .find(|&i| !blocking(&placed, i, false))
            .or_else(|| (0..n).filter(unplaced).find(|&i| sampled[i]))
            .or_else(|| {
                (0..n)
                    .filter(unplaced)
                    .find(|&i| !blocking(&placed, i, true))
            })
            .unwrap_or_else(|| {
                let i = (0..n).find(|&i| !placed[i]).expect("some instance is left");
                for l in links
                    .iter()
                    .filter(|l| l.to == i && !placed[l.from] && l.feeds_through)
                {
                    warnings.push(format!(
                        "gauss-seidel order: {} gets the value of the previous communication point although {} feeds through",
                        l.label, l.input
                    ));
                }
                i
            });
        placed[pick] = true;
        order.push(pick);
    }
    (order, warnings)
}

/// The order of a feedthrough pass (set the inputs of an instance whose
/// inputs feed through, read its outputs again): the feedthrough
/// connections sorted so that one comes after those that reach its
/// source output directly (between variables, as the FMUs declare their
/// dependencies), and their instances visited in that order; an instance
/// is visited again only when one it reads from was visited since. The
/// Gauss-Seidel order decides between equals and breaks a cycle (an
/// algebraic loop, which the pass is iterated on anyway).
pub fn feedthrough_pass_order(graph: &Graph) -> Vec<usize> {
    let cs = &graph.connections;
    let mut position = vec![0; graph.nodes.len()];
    for (p, &i) in graph.order.iter().enumerate() {
        position[i] = p;
    }
    let feedthrough: Vec<usize> = (0..cs.len()).filter(|&k| cs[k].feeds_through).collect();
    // k must come before j: j starts at an output that depends on the
    // input k ends at.
    let reaches = |k: usize, j: usize| {
        k != j
            && cs[j].from.instance == cs[k].to.instance
            && cs[j]
                .source_depends_on
                .as_ref()
                .is_none_or(|inputs| inputs.contains(&cs[k].to.vr))
    };
    let mut done = vec![false; cs.len()];
    let mut sorted = Vec::with_capacity(feedthrough.len());
    while sorted.len() < feedthrough.len() {
        let left = || feedthrough.iter().copied().filter(|&k| !done[k]);
        let rank = |&k: &usize| (position[cs[k].to.instance], k);
        let pick = left()
            .filter(|&j| !left().any(|k| reaches(k, j)))
            .min_by_key(rank)
            .or_else(|| left().min_by_key(rank))
            .expect("a connection is left");
        done[pick] = true;
        sorted.push(pick);
    }
    let mut visits: Vec<usize> = Vec::new();
    for k in sorted {
        let i = cs[k].to.instance;
        let again = match visits.iter().rposition(|&v| v == i) {
            None => true,
            Some(last) => visits[last + 1..].iter().any(|&v| {
                cs.iter()
                    .any(|c| c.feeds_through && c.from.instance == v && c.to.instance == i)
            }),
        };
        if again {
            visits.push(i);
        }
    }
    visits
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(from: usize, to: usize, feeds_through: bool) -> OrderLink {
        OrderLink {
            from,
            to,
            feeds_through,
            label: format!("{from} -> {to}"),
            input: format!("{to}.u"),
        }
    }

    /// The paper system: bec 0, dpa 1, dpf 2, mpl 3, sep 4; bec's y and
    /// sep's y_base (and u) feed through, the valves' and cylinder's
    /// inputs do not.
    fn paper(bec_feeds_through: bool) -> Vec<OrderLink> {
        vec![
            link(0, 1, false),
            link(0, 1, false),
            link(0, 2, false),
            link(0, 4, true),
            link(1, 3, false),
            link(2, 3, false),
            link(3, 4, true),
            link(3, 4, false),
            link(4, 0, bec_feeds_through),
        ]
    }

    const SAMPLED_BEC: [bool; 5] = [true, false, false, false, false];

    #[test]
    fn a_sampled_controller_with_feedthrough_still_steps_first() {
        let (order, warnings) = order_of(&paper(true), &SAMPLED_BEC);
        assert_eq!(order, [0, 1, 2, 3, 4]);
        assert!(warnings.is_empty(), "{warnings:?}");
        // Without feedthrough (the controller before it declared any),
        // the same order.
        assert_eq!(order_of(&paper(false), &SAMPLED_BEC).0, order);
    }

    #[test]
    fn without_the_sample_period_the_loop_breaks_where_inputs_do_not_feed_through() {
        // Nothing marks bec: the cycle breaks at dpa, the first instance
        // whose inputs from it do not feed through; bec steps after the
        // cylinder (it would sample y of the step's end), and sep, whose
        // u feeds through, after bec.
        let (order, warnings) = order_of(&paper(true), &[false; 5]);
        assert_eq!(order, [1, 2, 3, 0, 4]);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("4 -> 0"), "{warnings:?}");
    }

    #[test]
    fn a_sampled_instance_goes_first_even_when_declared_last() {
        // The same system declared with the controller last (index 4).
        let perm = [4, 0, 1, 2, 3]; // paper index -> declared index
        let links: Vec<OrderLink> = paper(true)
            .into_iter()
            .map(|l| link(perm[l.from], perm[l.to], l.feeds_through))
            .collect();
        let mut sampled = [false; 5];
        sampled[4] = true;
        assert_eq!(order_of(&links, &sampled).0, [4, 0, 1, 2, 3]);
    }

    #[test]
    fn free_instances_still_come_before_a_sampled_one() {
        // A source feeding the sampled instance steps before it.
        let links = [link(1, 0, true), link(0, 2, false), link(2, 0, false)];
        assert_eq!(order_of(&links, &[true, false, false]).0, [1, 0, 2]);
    }

    #[test]
    fn a_loop_no_order_can_respect_is_warned_about() {
        let links = [link(0, 1, true), link(1, 0, true)];
        let (order, warnings) = order_of(&links, &[false, false]);
        assert_eq!(order, [0, 1]);
        assert_eq!(warnings.len(), 1, "{warnings:?}");
        assert!(warnings[0].contains("1 -> 0"), "{warnings:?}");
    }

    #[test]
    fn a_feedthrough_pass_visits_the_piezo_before_the_controller() {
        // GS order bec first, but in the pass bec reads sep's y_load,
        // which answers sep's y_base only after sep's own visit.
        let mut g = Graph::chain(&["bec", "dpa", "dpf", "mpl", "sep"]);
        g.connect_real(0, 36, 1, 0)
            .connect_real(0, 38, 2, 0)
            .connect_feedthrough(0, 39, 4, 0)
            .connect_real(1, 27, 3, 0)
            .connect_real(2, 31, 3, 1)
            .connect_feedthrough(3, 34, 4, 1)
            .connect_feedthrough(4, 29, 0, 0);
        // bec's u_a depends on y; sep's y_load on y_base, not on u.
        g.connections[2].source_depends_on = Some(vec![0]);
        g.connections[6].source_depends_on = Some(vec![1]);
        // sep again after bec: its u changed (its current depends on it).
        assert_eq!(feedthrough_pass_order(&g), [4, 0, 4]);

        // A loop of feedthrough: broken in the Gauss-Seidel order.
        let mut g = Graph::chain(&["a", "b"]);
        g.connect_feedthrough(0, 1, 1, 0)
            .connect_feedthrough(1, 1, 0, 0);
        assert_eq!(feedthrough_pass_order(&g), [0, 1]);
    }
}
