//! The published interface of the `valve` FMU: every variable's value
//! reference, name and type, as hosts, the `.ssd` systems and saved
//! parameter sets know them. Written down from the shipped
//! modelDescription.xml, not from the struct: a reordered, renamed or
//! renumbered field fails here. Changing this list is changing the FMU's
//! interface (say so in the changelog).

use fmu_export::{Kind, ModelVariables};
use valve::Valve;

const PUBLISHED: &[(u32, &str, Kind)] = &[
    (0, "u1", Kind::Real),
    (1, "u2", Kind::Real),
    (2, "configuration", Kind::Integer),
    (3, "d_n", Kind::Real),
    (4, "d_s", Kind::Real),
    (5, "l_s", Kind::Real),
    (6, "l_a", Kind::Real),
    (7, "z_max", Kind::Real),
    (8, "R", Kind::Real),
    (9, "N", Kind::Real),
    (10, "A", Kind::Real),
    (11, "d", Kind::Real),
    (12, "l_c", Kind::Real),
    (13, "mu_r", Kind::Real),
    (14, "mu_r_sat", Kind::Real),
    (15, "B_s", Kind::Real),
    (16, "alpha", Kind::Real),
    (17, "m_r", Kind::Real),
    (18, "F_0_arc", Kind::Real),
    (19, "k_arc", Kind::Real),
    (20, "F_fe", Kind::Real),
    (21, "c_fe", Kind::Real),
    (22, "z_n", Kind::Real),
    (23, "overlap", Kind::Real),
    (24, "section_nominal", Kind::Real),
    (25, "phi_0", Kind::Real),
    (26, "tau_coil", Kind::Real),
    (27, "section_supply_1", Kind::Real),
    (28, "section_1_exhaust", Kind::Real),
    (29, "section_supply_2", Kind::Real),
    (30, "section_2_exhaust", Kind::Real),
    (31, "opening", Kind::Real),
    (32, "z", Kind::Real),
    (33, "i1", Kind::Real),
    (34, "i2", Kind::Real),
    (35, "phi1", Kind::Real),
    (36, "phi2", Kind::Real),
    (37, "v_spool", Kind::Real),
    (38, "F_magnetic", Kind::Real),
    (43, "C_edge", Kind::Real),
];

#[test]
fn value_references_names_and_types_are_the_published_ones() {
    let ours: Vec<(u32, &str, Kind)> = Valve::VARIABLES
        .iter()
        .map(|v| (v.value_reference, v.name, v.kind))
        .collect();
    assert_eq!(ours, PUBLISHED);
}
