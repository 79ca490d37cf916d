//! The published interface of the `gain` FMU: every variable's value
//! reference, name and type, as hosts, the `.ssd` systems and saved
//! parameter sets know them. Written down from the shipped
//! modelDescription.xml, not from the struct: a reordered, renamed or
//! renumbered field fails here. Changing this list is changing the FMU's
//! interface (say so in the changelog).

use fmu_export::{Kind, ModelVariables};
use gain::Gain;

const PUBLISHED: &[(u32, &str, Kind)] = &[
    (0, "u", Kind::Real),
    (1, "k", Kind::Real),
    (2, "offset", Kind::Real),
    (3, "y", Kind::Real),
];

#[test]
fn value_references_names_and_types_are_the_published_ones() {
    let ours: Vec<(u32, &str, Kind)> = Gain::VARIABLES
        .iter()
        .map(|v| (v.value_reference, v.name, v.kind))
        .collect();
    assert_eq!(ours, PUBLISHED);
}
