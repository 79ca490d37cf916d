//! The piezo's `<ModelStructure>` against its code: every initial
//! unknown has its own dependency list (none means "all knowns", an
//! algebraic loop to a host), and perturbing a known moves only the
//! unknowns that list it.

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
