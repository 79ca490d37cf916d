//! One FMU of the system run on its own through the import layer, with an
//! input signal written in code: the bench tests of the paper's figures
//! that are not part of the positioning run (Fig. 18: the piezo stage
//! under a slow voltage triangle; Fig. 11: the valve's electromagnet under
//! a voltage step). The instance gets the same parameter values as in the
//! system; its other inputs keep their start values.

use std::os::raw::c_int;

use pneutronic::import::{Instance, InstanceOptions};
use pneutronic::wiring::Typed;
use pneutronic::Error;

use crate::Unit;

/// A run of one instance: time, the driven input, the asked outputs.
#[derive(Debug, Clone, Default)]
pub struct Bench {
    pub time: Vec<f64>,
    pub input: Vec<f64>,
    /// One per output asked for, as long as `time`.
    pub outputs: Vec<Vec<f64>>,
}

/// Run `unit` from 0 to `t_end` in steps of `h`, its driven input set to
/// `signal(t_n)` before each step (held over it), recording `outputs`
/// (Real variables) at every communication point.
pub fn drive(
    unit: &Unit,
    signal: impl Fn(f64) -> f64,
    outputs: &[&str],
    t_end: f64,
    h: f64,
) -> Result<Bench, Error> {
    let fmu = &unit.fmu;
    let vr_of = |name: &str| {
        fmu.variable(name)
            .map(|(_, v)| v.value_reference)
            .ok_or_else(|| {
                Error::system(format!("bench run of {}: no variable '{name}'", unit.name))
            })
    };
    let input = [vr_of(&unit.driven_input)?];
    let out_vr: Vec<u32> = outputs.iter().map(|n| vr_of(n)).collect::<Result<_, _>>()?;
    let mut inst = Instance::new(
        fmu.clone(),
        &format!("{}-bench", unit.name),
        &InstanceOptions::default(),
    )?;
    let steps = (t_end / h).round() as u64;
    inst.setup_experiment(None, 0.0, Some(steps as f64 * h))?;
    for (vr, value) in &unit.settings {
        let vr = [*vr];
        match value {
            Typed::Real(x) => inst.set_real(&vr, &[*x])?,
            Typed::Integer(i) => inst.set_integer(&vr, &[*i])?,
            Typed::Boolean(b) => inst.set_boolean(&vr, &[*b as c_int])?,
            Typed::String(s) => inst.set_string(&vr, std::slice::from_ref(s))?,
        }
    }
    inst.set_real(&input, &[signal(0.0)])?;
    inst.enter_initialization_mode()?;
    inst.exit_initialization_mode(0.0)?;
    let mut bench = Bench {
        outputs: vec![Vec::new(); outputs.len()],
        ..Default::default()
    };
    let mut values = vec![0.0; outputs.len()];
    let mut record =
        |inst: &mut Instance, bench: &mut Bench, t: f64, u: f64| -> Result<(), Error> {
            inst.get_real(&out_vr, &mut values)?;
            bench.time.push(t);
            bench.input.push(u);
            for (o, x) in bench.outputs.iter_mut().zip(&values) {
                o.push(*x);
            }
            Ok(())
        };
    record(&mut inst, &mut bench, 0.0, signal(0.0))?;
    for n in 0..steps {
        let t = n as f64 * h;
        let u = signal(t);
        inst.set_real(&input, &[u])?;
        inst.do_step(t, h)?;
        // the input held over the step is the one in force at its end
        record(&mut inst, &mut bench, (n + 1) as f64 * h, u)?;
    }
    inst.terminate()?;
    Ok(bench)
}

/// A triangle 0 -> `peak` -> 0 over `period` (then 0).
pub fn triangle(peak: f64, period: f64) -> impl Fn(f64) -> f64 {
    move |t| {
        let s = (t / period).clamp(0.0, 1.0);
        peak * (1.0 - (2.0 * s - 1.0).abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_triangle_rises_and_falls_once() {
        let f = triangle(10.0, 4.0);
        assert_eq!(f(0.0), 0.0);
        assert_eq!(f(1.0), 5.0);
        assert_eq!(f(2.0), 10.0);
        assert_eq!(f(3.0), 5.0);
        assert_eq!(f(4.0), 0.0);
        assert_eq!(f(5.0), 0.0);
    }
}
