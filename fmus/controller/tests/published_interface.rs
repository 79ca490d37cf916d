//! The published interface of the `controller` FMU: every variable's value
//! reference, name and type, as hosts, the `.ssd` systems and saved
//! parameter sets know them. Written down from the shipped
//! modelDescription.xml, not from the struct: a reordered, renamed or
//! renumbered field fails here. Changing this list is changing the FMU's
//! interface (say so in the changelog).

use controller::Controller;
use fmu_export::{Kind, ModelVariables};

const PUBLISHED: &[(u32, &str, Kind)] = &[
    (0, "y", Kind::Real),
    (1, "T_s", Kind::Real),
    (2, "resolution", Kind::Real),
    (3, "y_p", Kind::Real),
    (4, "y_r", Kind::Real),
    (5, "y_f0", Kind::Real),
    (6, "y_f0_from_eq31", Kind::Boolean),
    (7, "m_r", Kind::Real),
    (8, "c_eta", Kind::Real),
    (9, "F_resist", Kind::Real),
    (10, "v_f", Kind::Real),
    (11, "y_limit", Kind::Real),
    (12, "eps_p", Kind::Real),
    (13, "eps_piezo", Kind::Real),
    (14, "piezo_range", Kind::Real),
    (15, "lambda0", Kind::Real),
    (16, "lambda_grow", Kind::Real),
    (17, "lambda_shrink", Kind::Real),
    (18, "lambda_min", Kind::Real),
    (19, "lambda_max", Kind::Real),
    (20, "secant", Kind::Boolean),
    (21, "kp_piezo", Kind::Real),
    (22, "ki_piezo", Kind::Real),
    (23, "u_a_nominal", Kind::Real),
    (24, "u_a_min", Kind::Real),
    (25, "u_a_max", Kind::Real),
    (26, "u_coil", Kind::Real),
    (27, "max_trials", Kind::Integer),
    (28, "t_standstill", Kind::Real),
    (29, "rest_band", Kind::Real),
    (30, "t_brake", Kind::Real),
    (31, "t_settle", Kind::Real),
    (32, "t_piezo_saturation", Kind::Real),
    (33, "t_stall", Kind::Real),
    (34, "t_timeout", Kind::Real),
    (35, "predictive_switch", Kind::Boolean),
    (36, "u1", Kind::Real),
    (37, "u2", Kind::Real),
    (38, "u3", Kind::Real),
    (39, "u_a", Kind::Real),
    (40, "phase", Kind::Integer),
    (41, "trial", Kind::Integer),
    (42, "y_f", Kind::Real),
    (43, "epsilon", Kind::Real),
    (44, "done", Kind::Boolean),
    (45, "lambda", Kind::Real),
    (46, "y_q", Kind::Real),
    (47, "f_piezo_stage", Kind::Real),
    (48, "zeta_piezo_stage", Kind::Real),
    (49, "t_release", Kind::Real),
    (50, "d_rr_coast0", Kind::Real),
    (51, "timer_switch", Kind::Boolean),
    (52, "t_rr_speed", Kind::Real),
    (53, "eps_gross", Kind::Real),
    (54, "trials_gross", Kind::Integer),
];

#[test]
fn value_references_names_and_types_are_the_published_ones() {
    let ours: Vec<(u32, &str, Kind)> = Controller::VARIABLES
        .iter()
        .map(|v| (v.value_reference, v.name, v.kind))
        .collect();
    assert_eq!(ours, PUBLISHED);
}
