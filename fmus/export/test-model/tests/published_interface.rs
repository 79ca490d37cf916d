//! The published interface of the `lag` FMU: every variable's value
//! reference, name and type, as hosts, the `.ssd` systems and saved
//! parameter sets know them. Written down from the shipped
//! modelDescription.xml, not from the struct: a reordered, renamed or
//! renumbered field fails here. Changing this list is changing the FMU's
//! interface (say so in the changelog).

use fmu_export::{Kind, ModelVariables};
use lag::Lag;

const PUBLISHED: &[(u32, &str, Kind)] = &[
    (0, "u", Kind::Real),
    (1, "k", Kind::Real),
    (2, "tau", Kind::Real),
    (3, "y0", Kind::Real),
    (4, "threshold", Kind::Real),
    (5, "panic_at", Kind::Real),
    (6, "discard_at", Kind::Real),
    (7, "y", Kind::Real),
    (8, "crossings", Kind::Integer),
    (9, "above", Kind::Boolean),
];

#[test]
fn value_references_names_and_types_are_the_published_ones() {
    let ours: Vec<(u32, &str, Kind)> = Lag::VARIABLES
        .iter()
        .map(|v| (v.value_reference, v.name, v.kind))
        .collect();
    assert_eq!(ours, PUBLISHED);
}
