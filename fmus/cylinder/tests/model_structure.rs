//! The cylinder's `<ModelStructure>` against its code: every initial
//! unknown has its own dependency list (none means "all knowns", an
//! algebraic loop to a host), and perturbing a known moves only the
//! unknowns that list it.

use cylinder::Cylinder;
use fmu_export::structure_probe;

#[test]
fn every_initial_unknown_lists_its_dependencies() {
    structure_probe::assert_initial_unknowns_list_dependencies::<Cylinder>();
}

#[test]
fn initial_unknowns_move_only_with_the_knowns_they_list() {
    structure_probe::assert_initial_unknowns_move_only_with_their_list::<Cylinder>();
}

#[test]
fn derivatives_move_only_with_the_states_and_inputs_they_list() {
    structure_probe::assert_derivatives_move_only_with_their_list::<Cylinder>(
        &[
            (0, 2e-6),
            (1, 1e-6),
            (2, 1e-6),
            (3, 2e-6),
            (4, 0.5),
            (5, 10.0),
        ],
        20,
        0.05,
    );
}
