//! The controller's `<ModelStructure>` against its code: every initial
//! unknown has its own dependency list (none means "all knowns", an
//! algebraic loop to a host), and perturbing a known moves only the
//! unknowns that list it.

use controller::Controller;
use fmu_export::structure_probe;

#[test]
fn every_initial_unknown_lists_its_dependencies() {
    structure_probe::assert_initial_unknowns_list_dependencies::<Controller>();
}

#[test]
fn initial_unknowns_move_only_with_the_knowns_they_list() {
    structure_probe::assert_initial_unknowns_move_only_with_their_list::<Controller>();
}

#[test]
fn outputs_move_only_with_the_inputs_they_list() {
    // Through Reference into AR: at each sample instant a set of y runs
    // the sample, so the outputs answer y (declared).
    let found = structure_probe::outputs::<Controller>(&[(0, 0.0)], 40, 1e-3);
    assert!(found.unlisted.is_empty(), "{:#?}", found.unlisted);
    assert!(
        !found.moved.is_empty(),
        "a perturbed y moves some output at a sample instant"
    );
}
