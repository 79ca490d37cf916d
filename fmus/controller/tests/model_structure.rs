//! The controller's `<ModelStructure>` against its code: every initial
//! unknown has its own dependency list (none means "all knowns", an
//! algebraic loop to a host), and perturbing a known moves only the
//! unknowns that list it.

use controller::Controller;
use fmu_export::{describe, structure_probe};

#[test]
fn every_initial_unknown_lists_its_dependencies() {
    let d = describe::<Controller>().unwrap().description;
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
    let found = structure_probe::initial_unknowns::<Controller>();
    println!(
        "not probed (no perturbation accepted): {:?}",
        found.not_probed
    );
    println!("dependencies seen to act: {}", found.moved.len());
    assert!(found.unlisted.is_empty(), "{:#?}", found.unlisted);
}
