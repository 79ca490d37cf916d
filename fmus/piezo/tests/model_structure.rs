//! The piezo's `<ModelStructure>` against its code: every initial
//! unknown has its own dependency list (none means "all knowns", an
//! algebraic loop to a host), and perturbing a known moves only the
//! unknowns that list it; the same for the state derivatives of model
//! exchange.

use fmu_export::structure_probe;
use piezo::Piezo;

#[test]
fn every_initial_unknown_lists_its_dependencies() {
    structure_probe::assert_initial_unknowns_list_dependencies::<Piezo>();
}

#[test]
fn initial_unknowns_move_only_with_the_knowns_they_list() {
    structure_probe::assert_initial_unknowns_move_only_with_their_list::<Piezo>();
}

#[test]
fn derivatives_move_only_with_the_states_and_inputs_they_list() {
    // u = 5 V (mid-travel), the slide decelerating at 3 m/s2; states
    // spread by 5 % of their nominals around the initial equilibrium.
    structure_probe::assert_derivatives_move_only_with_their_list::<Piezo>(
        &[(0, 5.0), (2, 3.0)],
        20,
        0.05,
    );
}
