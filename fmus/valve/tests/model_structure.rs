//! The valve's `<ModelStructure>` against its code: every initial
//! unknown has its own dependency list (none means "all knowns", an
//! algebraic loop to a host), and perturbing a known moves only the
//! unknowns that list it.

use fmu_export::structure_probe;
use valve::Valve;

#[test]
fn every_initial_unknown_lists_its_dependencies() {
    structure_probe::assert_initial_unknowns_list_dependencies::<Valve>();
}

#[test]
fn initial_unknowns_move_only_with_the_knowns_they_list() {
    structure_probe::assert_initial_unknowns_move_only_with_their_list::<Valve>();
}

#[test]
fn derivatives_move_only_with_the_states_and_inputs_they_list() {
    structure_probe::assert_derivatives_move_only_with_their_list::<Valve>(&[(0, 24.0)], 20, 0.5);
}
