//! The lag's `<ModelStructure>` against its code: every initial
//! unknown has its own dependency list (none means "all knowns", an
//! algebraic loop to a host), and perturbing a known moves only the
//! unknowns that list it.

use fmu_export::{describe, structure_probe};
use lag::Lag;

#[test]
fn every_initial_unknown_lists_its_dependencies() {
    let d = describe::<Lag>().unwrap().description;
    let list = d
        .model_structure
        .initial_unknowns
        .expect("initial unknowns");
    for u in &list.unknowns {
        assert!(
            u.dependencies.is_some(),
            "unknown {} depends on all",
            u.index
        );
    }
}

#[test]
fn initial_unknowns_move_only_with_the_knowns_they_list() {
    let found = structure_probe::initial_unknowns::<Lag>();
    println!(
        "not probed (no perturbation accepted): {:?}",
        found.not_probed
    );
    println!("dependencies seen to act: {}", found.moved.len());
    assert!(found.unlisted.is_empty(), "{:#?}", found.unlisted);
}

#[test]
fn derivatives_move_only_with_the_states_and_inputs_they_list() {
    let found = structure_probe::derivatives::<Lag>(&[(0, 0.7)], 20, 0.5);
    println!("dependencies seen to act: {}", found.moved.len());
    assert!(found.unlisted.is_empty(), "{:#?}", found.unlisted);
}
