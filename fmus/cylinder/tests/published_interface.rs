//! The published interface of the `cylinder` FMU: every variable's value
//! reference, name and type, as hosts, the `.ssd` systems and saved
//! parameter sets know them. Written down from the shipped
//! modelDescription.xml, not from the struct: a reordered, renamed or
//! renumbered field fails here. Changing this list is changing the FMU's
//! interface (say so in the changelog).

use cylinder::Cylinder;
use fmu_export::{Kind, ModelVariables};

const PUBLISHED: &[(u32, &str, Kind)] = &[
    (0, "section_supply_1", Kind::Real),
    (1, "section_1_exhaust", Kind::Real),
    (2, "section_supply_2", Kind::Real),
    (3, "section_2_exhaust", Kind::Real),
    (4, "brake_opening", Kind::Real),
    (5, "F_r", Kind::Real),
    (6, "P_a", Kind::Real),
    (7, "S_P", Kind::Real),
    (8, "stroke", Kind::Real),
    (9, "V_P0", Kind::Real),
    (10, "m_r", Kind::Real),
    (11, "c_eta", Kind::Real),
    (12, "friction_on", Kind::Boolean),
    (13, "F_coulomb", Kind::Real),
    (14, "F_static", Kind::Real),
    (15, "v_stribeck", Kind::Real),
    (16, "F_brake_hold", Kind::Real),
    (17, "F_brake_slip", Kind::Real),
    (18, "t_brake_engage", Kind::Real),
    (19, "t_brake_release", Kind::Real),
    (20, "section_throttle_1", Kind::Real),
    (21, "section_throttle_2", Kind::Real),
    (22, "K", Kind::Real),
    (23, "b", Kind::Real),
    (24, "b_lam", Kind::Real),
    (25, "flow_law", Kind::Integer),
    (26, "chi", Kind::Real),
    (27, "R", Kind::Real),
    (28, "T_a", Kind::Real),
    (29, "P_0", Kind::Real),
    (30, "y_start", Kind::Real),
    (31, "v_start", Kind::Real),
    (32, "P1_start", Kind::Real),
    (33, "P2_start", Kind::Real),
    (34, "y", Kind::Real),
    (35, "v", Kind::Real),
    (36, "a", Kind::Real),
    (37, "P1", Kind::Real),
    (38, "P2", Kind::Real),
    (39, "qm1", Kind::Real),
    (40, "qm2", Kind::Real),
    (41, "brake_engaged", Kind::Boolean),
    (42, "F_friction", Kind::Real),
    (43, "m1", Kind::Real),
    (44, "m2", Kind::Real),
    (45, "T1", Kind::Real),
    (46, "T2", Kind::Real),
    (47, "brake_pressure", Kind::Real),
    (48, "P_exhaust_1", Kind::Real),
    (49, "P_exhaust_2", Kind::Real),
    (50, "motion_mode", Kind::Integer),
    (65, "thermal_model", Kind::Integer),
    (66, "hA_wall", Kind::Real),
    (67, "T_wall", Kind::Real),
    (68, "V_tube_1", Kind::Real),
    (69, "V_tube_2", Kind::Real),
    (70, "m_iso", Kind::Real),
    (71, "b_throttle", Kind::Real),
    (72, "C_throttle_1", Kind::Real),
    (73, "C_throttle_2", Kind::Real),
    (74, "t_brake_rise", Kind::Real),
    (75, "brake_travel", Kind::Real),
];

#[test]
fn value_references_names_and_types_are_the_published_ones() {
    let ours: Vec<(u32, &str, Kind)> = Cylinder::VARIABLES
        .iter()
        .map(|v| (v.value_reference, v.name, v.kind))
        .collect();
    assert_eq!(ours, PUBLISHED);
}
