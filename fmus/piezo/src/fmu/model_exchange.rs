//! The piezo in model exchange: the same SEP system a host's solver
//! integrates, with the hysteresis mapped onto FMI's event model.
//!
//! - States: the eight of `physics::sep`, always (the creep states rest
//!   when creep is off), so the description names one fixed list.
//!   V_amp, x and x_dot are the model's own variables; the Bouc-Wen state
//!   h and the creep states are added (`h_bw`, `z_creep_*`).
//! - Bouc-Wen: h is an ordinary state; its rate has |dV/dt| in it, which
//!   only changes sign where u jumps, an event anyway.
//! - Prandtl-Ishlinskii: the play operators' outputs stay discrete states,
//!   committed in event mode (`event_update`), not continuous states. Why:
//!   u is a discrete input, so a host changes it only at events, and
//!   between two events the amplifier moves V monotonically towards its
//!   set point (`physics::amplifier`). Over a monotone sweep the play
//!   output is `clamp(memory, V - r, V)` of the memory at the sweep's
//!   start, exactly, whatever steps the host's solver takes, and that is
//!   what the right-hand side evaluates. As continuous states the
//!   operators would need a rate that switches between dV/dt and 0 at
//!   every band edge (n event indicators more, and drift of w off the
//!   band's edge between them), for the same trajectory.
//! - Event indicators: the clearances to the two travel stops, where the
//!   contact force switches on.

use fmu_export::ode::{EventAction, OdeModel};
use fmu_export::{ContinuousState, ModelError, ModelExchange, StepContext};

use super::{vr, Piezo};

/// Value references of the states without a model variable of their own.
const H_BW: u32 = 41;
const Z_CREEP: [u32; 4] = [42, 43, 44, 45];
/// Value reference of der(state i): 46 + i.
const DERIVATIVES: u32 = 46;

const fn own(
    state: u32,
    i: u32,
    name: &'static str,
    unit: &'static str,
    deps: &'static [u32],
) -> ContinuousState {
    ContinuousState {
        state,
        added: None,
        derivative: ContinuousState::derivative(name, DERIVATIVES + i, "", Some(unit)),
        depends_on: Some(deps),
    }
}

const fn added(
    state: u32,
    i: u32,
    name: &'static str,
    description: &'static str,
    derivative: &'static str,
    deps: &'static [u32],
) -> ContinuousState {
    ContinuousState {
        state,
        added: Some(ContinuousState::local(name, state, description, Some("m"))),
        derivative: ContinuousState::derivative(derivative, DERIVATIVES + i, "", Some("m/s")),
        depends_on: Some(deps),
    }
}

/// In the order of `physics::sep` (V, H, X, XDOT, Z0..Z3).
pub(super) const CONTINUOUS_STATES: &[ContinuousState] = &[
    // The amplifier: its lag and slew limit towards gain·u.
    own(vr::V_AMP, 0, "der(V_amp)", "V/s", &[vr::V_AMP, vr::U]),
    // Bouc-Wen: the rate law in h and dV/dt.
    added(
        H_BW,
        1,
        "h_bw",
        "Bouc-Wen hysteretic state h (0 unless hysteresis = 0)",
        "der(h_bw)",
        &[H_BW, vr::V_AMP, vr::U],
    ),
    own(vr::X, 2, "der(x)", "m/s", &[vr::X_DOT]),
    // Eq. 18: F_a from y_free (V, h, creep; the play memory is discrete,
    // not a known) and x, the stops, the slide's acceleration.
    own(
        vr::X_DOT,
        3,
        "der(x_dot)",
        "m/s2",
        &[
            vr::V_AMP,
            H_BW,
            Z_CREEP[0],
            Z_CREEP[1],
            Z_CREEP[2],
            Z_CREEP[3],
            vr::X,
            vr::X_DOT,
            vr::A_BASE,
        ],
    ),
    // Creep: each element follows the hysteresis output y_h(V, h).
    added(
        Z_CREEP[0],
        4,
        "z_creep_0",
        "Creep element, tau = 0.1 s (0 unless creep)",
        "der(z_creep_0)",
        &[Z_CREEP[0], vr::V_AMP, H_BW],
    ),
    added(
        Z_CREEP[1],
        5,
        "z_creep_1",
        "Creep element, tau = 1 s (0 unless creep)",
        "der(z_creep_1)",
        &[Z_CREEP[1], vr::V_AMP, H_BW],
    ),
    added(
        Z_CREEP[2],
        6,
        "z_creep_2",
        "Creep element, tau = 10 s (0 unless creep)",
        "der(z_creep_2)",
        &[Z_CREEP[2], vr::V_AMP, H_BW],
    ),
    added(
        Z_CREEP[3],
        7,
        "z_creep_3",
        "Creep element, tau = 100 s (0 unless creep)",
        "der(z_creep_3)",
        &[Z_CREEP[3], vr::V_AMP, H_BW],
    ),
];

impl ModelExchange for Piezo {
    fn continuous(&mut self) -> &mut dyn OdeModel {
        self
    }

    /// The outputs from the states and inputs the host set.
    fn update_outputs(&mut self, _t: f64) {
        self.update_outputs_at((self.y_base, self.a_base));
    }

    /// The end of a monotone sweep of V (u may jump now): commit the
    /// play operators at the present voltage, as co-simulation does at
    /// every communication point.
    fn event_update(&mut self, _cx: &StepContext, _t: f64) -> Result<EventAction, ModelError> {
        self.sep.commit(&self.states, &mut self.memory);
        Ok(EventAction::Continue)
    }
}
