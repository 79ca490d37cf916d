//! The published interface of the `piezo` FMU: every variable's value
//! reference, name and type, as hosts, the `.ssd` systems and saved
//! parameter sets know them. Written down from the shipped
//! modelDescription.xml, not from the struct: a reordered, renamed or
//! renumbered field fails here. Changing this list is changing the FMU's
//! interface (say so in the changelog).

use fmu_export::{Kind, ModelVariables};
use piezo::Piezo;

const PUBLISHED: &[(u32, &str, Kind)] = &[
    (0, "u", Kind::Real),
    (1, "y_base", Kind::Real),
    (2, "a_base", Kind::Real),
    (3, "gain", Kind::Real),
    (4, "V_amp_min", Kind::Real),
    (5, "V_amp_max", Kind::Real),
    (6, "bandwidth", Kind::Real),
    (7, "I_max", Kind::Real),
    (8, "C_s", Kind::Real),
    (9, "beta", Kind::Real),
    (10, "stroke", Kind::Real),
    (11, "V_nominal", Kind::Real),
    (12, "hysteresis", Kind::Integer),
    (13, "bw_alpha", Kind::Real),
    (14, "bw_beta", Kind::Real),
    (15, "bw_gamma", Kind::Real),
    (16, "pi_operators", Kind::Integer),
    (17, "pi_threshold_step", Kind::Real),
    (18, "pi_weight_ratio", Kind::Real),
    (19, "creep", Kind::Boolean),
    (20, "creep_per_decade", Kind::Real),
    (21, "m", Kind::Real),
    (22, "c", Kind::Real),
    (23, "k", Kind::Real),
    (24, "d_bw", Kind::Real),
    (25, "pi_p0", Kind::Real),
    (26, "x_static", Kind::Real),
    (27, "f_stage", Kind::Real),
    (28, "x", Kind::Real),
    (29, "y_load", Kind::Real),
    (30, "V_amp", Kind::Real),
    (31, "i_stack", Kind::Real),
    (32, "F_a", Kind::Real),
    (33, "x_dot", Kind::Real),
    (34, "y_free", Kind::Real),
    (35, "m_payload", Kind::Real),
    (36, "x_stop_min", Kind::Real),
    (37, "x_stop_max", Kind::Real),
    (38, "k_stop", Kind::Real),
    (39, "c_stop", Kind::Real),
    (40, "zeta_stage", Kind::Real),
];

#[test]
fn value_references_names_and_types_are_the_published_ones() {
    let ours: Vec<(u32, &str, Kind)> = Piezo::VARIABLES
        .iter()
        .map(|v| (v.value_reference, v.name, v.kind))
        .collect();
    assert_eq!(ours, PUBLISHED);
}
