//! Scripted drives of the shipped FMUs through [`fmu_export::Instance`]
//! (the object every C function of an FMU forwards to), for the one-run
//! table (`cargo run --release -p fmu-bench`) and the allocation test.
//!
//! Each case starts an instance, runs it into its steady regime, then
//! times `doStep` over a fixed number of 1 ms steps with inputs set
//! between steps as a master would. "Driven" follows a script close to
//! the paper run (coils switched, a slide moved back and forth, a piezo
//! command changed every sample); "at rest" holds every input.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use fmu_export::fmi2::c_api::fmi2Status;
use fmu_export::{describe, Instance, Logger, Model, ModelVariables};

/// Communication step of the paper system [s], the cases' default.
pub const H: f64 = 1e-3;

/// The cases' communication step as bits; 0: [`H`].
static STEP_BITS: AtomicU64 = AtomicU64::new(0);

/// Step every case of this process with `h` instead of [`H`] (the cost of
/// a doStep at small steps, where its fixed part dominates); the scripts
/// keep their timing in seconds.
pub fn set_step_size(h: f64) {
    assert!(h > 0.0 && h.is_finite(), "a step size is > 0, got {h}");
    STEP_BITS.store(h.to_bits(), Ordering::Relaxed);
}

/// The communication step of the cases [s].
pub fn step_size() -> f64 {
    match STEP_BITS.load(Ordering::Relaxed) {
        0 => H,
        bits => f64::from_bits(bits),
    }
}

/// A started instance of `M` (initialised, ready for doStep at t = 0).
pub fn started<M: Model>() -> Instance<M> {
    let d = describe::<M>().expect("the model describes itself");
    // Instances borrow their GUID for the life of the process, as in an FMU.
    let guid: &'static str = Box::leak(d.guid.into_boxed_str());
    let mut i = Instance::<M>::new(guid, Logger::silent(), None);
    assert_eq!(i.setup_experiment(Some(1e-7), 0.0, None), fmi2Status::OK);
    assert_eq!(i.enter_initialization_mode(), fmi2Status::OK);
    assert_eq!(i.exit_initialization_mode(), fmi2Status::OK);
    i
}

/// The value reference of `name` in `M`.
pub fn vr<M: ModelVariables>(name: &str) -> u32 {
    M::spec_by_name(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// The coil voltages of the 5/3 valve at `t`: coil 1 for 100 ms, both
/// off for 100 ms, coil 2 for 100 ms, off again (0.4 s period).
pub fn coils(t: f64) -> [f64; 2] {
    match ((t / 0.1).floor() as i64).rem_euclid(4) {
        0 => [24.0, 0.0],
        2 => [0.0, 24.0],
        _ => [0.0, 0.0],
    }
}

/// One FMU under a drive.
pub trait Case {
    /// Set the inputs of step `k` (as a master would, between steps).
    fn set_inputs(&mut self, k: u64);
    /// Do step `k`: `fmi2DoStep(k·H, H)`.
    fn do_step(&mut self, k: u64);
    fn step(&mut self, k: u64) {
        self.set_inputs(k);
        self.do_step(k);
    }
}

/// Run `warm` steps, then time `steps` more: µs per timed step.
pub fn time_case(case: &mut dyn Case, warm: u64, steps: u64) -> f64 {
    for k in 0..warm {
        case.step(k);
    }
    let t0 = Instant::now();
    for k in warm..warm + steps {
        case.step(k);
    }
    t0.elapsed().as_secs_f64() * 1e6 / steps as f64
}

fn ok(s: fmi2Status, what: &str) {
    assert_eq!(s, fmi2Status::OK, "{what}");
}

/// The valve, its coils switched by [`coils`] or held off.
pub struct ValveCase {
    pub i: Instance<valve::Valve>,
    driven: bool,
    vr: [u32; 2],
}

impl ValveCase {
    pub fn new(driven: bool) -> Self {
        Self {
            i: started(),
            driven,
            vr: [vr::<valve::Valve>("u1"), vr::<valve::Valve>("u2")],
        }
    }
}

impl Case for ValveCase {
    fn set_inputs(&mut self, k: u64) {
        let u = if self.driven {
            coils(k as f64 * step_size())
        } else {
            [0.0; 2]
        };
        ok(self.i.set_real(&self.vr, &u), "valve inputs");
    }
    fn do_step(&mut self, k: u64) {
        ok(
            self.i.do_step(k as f64 * step_size(), step_size()),
            "valve doStep",
        );
    }
}

/// The cylinder fed by a valve under [`coils`] (the valve's steps are
/// part of the drive, not of the cylinder's time: see [`CylinderCase::step`]),
/// brake released; at rest: every section closed, brake engaged.
pub struct CylinderCase {
    pub i: Instance<cylinder::Cylinder>,
    valve: Option<ValveCase>,
    sections_out: [u32; 4],
    sections_in: [u32; 4],
    brake: u32,
    /// Time spent in the cylinder's doStep [s].
    pub busy: f64,
}

const SECTIONS: [&str; 4] = [
    "section_supply_1",
    "section_1_exhaust",
    "section_supply_2",
    "section_2_exhaust",
];

impl CylinderCase {
    pub fn new(driven: bool) -> Self {
        Self {
            i: started(),
            valve: driven.then(|| ValveCase::new(true)),
            sections_out: SECTIONS.map(vr::<valve::Valve>),
            sections_in: SECTIONS.map(vr::<cylinder::Cylinder>),
            brake: vr::<cylinder::Cylinder>("brake_opening"),
            busy: 0.0,
        }
    }
}

impl Case for CylinderCase {
    fn set_inputs(&mut self, k: u64) {
        let mut s = [0.0; 4];
        let brake = match &mut self.valve {
            Some(v) => {
                v.step(k);
                ok(v.i.get_real(&self.sections_out, &mut s), "valve outputs");
                1.0
            }
            None => 0.0,
        };
        ok(self.i.set_real(&self.sections_in, &s), "cylinder sections");
        ok(self.i.set_real(&[self.brake], &[brake]), "cylinder brake");
    }
    fn do_step(&mut self, k: u64) {
        let t0 = Instant::now();
        ok(
            self.i.do_step(k as f64 * step_size(), step_size()),
            "cylinder doStep",
        );
        self.busy += t0.elapsed().as_secs_f64();
    }
}

/// The piezo stage, its amplifier command changed every step (a PI
/// output around 5 V) or held at 0.
pub struct PiezoCase {
    pub i: Instance<piezo::Piezo>,
    driven: bool,
    u: u32,
}

impl PiezoCase {
    pub fn new(driven: bool) -> Self {
        Self {
            i: started(),
            driven,
            u: vr::<piezo::Piezo>("u"),
        }
    }
}

impl Case for PiezoCase {
    fn set_inputs(&mut self, k: u64) {
        let t = k as f64 * step_size();
        let u = if self.driven {
            5.0 + 2.0 * (2.0 * std::f64::consts::PI * 5.0 * t).sin()
        } else {
            0.0
        };
        ok(self.i.set_real(&[self.u], &[u]), "piezo input");
    }
    fn do_step(&mut self, k: u64) {
        ok(
            self.i.do_step(k as f64 * step_size(), step_size()),
            "piezo doStep",
        );
    }
}

/// The one-state lag, its input a square wave of 50 ms (driven) or 0.
pub struct LagCase {
    pub i: Instance<lag::Lag>,
    driven: bool,
    u: u32,
}

impl LagCase {
    pub fn new(driven: bool) -> Self {
        Self {
            i: started(),
            driven,
            u: vr::<lag::Lag>("u"),
        }
    }
}

impl Case for LagCase {
    fn set_inputs(&mut self, k: u64) {
        let t = k as f64 * step_size();
        let u = if self.driven && (t / 0.05).floor() as i64 % 2 == 0 {
            1.0
        } else {
            0.0
        };
        ok(self.i.set_real(&[self.u], &[u]), "lag input");
    }
    fn do_step(&mut self, k: u64) {
        ok(
            self.i.do_step(k as f64 * step_size(), step_size()),
            "lag doStep",
        );
    }
}
