//! The start-up: the paper system read through the master's wiring (the
//! same `systems/positioning.ssd`, the same parameter values in the same
//! order, the FMUs' own variable tables), its instances as the model
//! crates' structs, initialized the way the master initializes the FMUs
//! (outputs propagated through the connections in its Gauss-Seidel order
//! until nothing changes), but by calling each model directly, without FMI.
//!
//! The monolithic plant ([`crate::plant::Plant`]) and the controller are
//! then built from these initialized structs, so their initial states are
//! by construction those of each FMU's `initialize`.

use std::any::Any;
use std::path::Path;

use controller::Controller;
use cylinder::Cylinder;
use fmu_export::StepContext;
use piezo::Piezo;
use valve::Valve;

use pneutronic::order::gauss_seidel_order;
use pneutronic::wiring::{wire, Typed, VarRef, Wiring};
use pneutronic::SystemDescription;
use pneutronic_paper::Roles;

use crate::part::{part_of, Part};
use crate::plant;
use crate::Error;

/// The instances of the paper system, by role (named by the system's
/// `org.pneutronic.paper` annotation; in `positioning.ssd` bec, dpa, dpf,
/// mpl, sep).
#[derive(Debug, Clone)]
pub struct Fmus {
    /// Controller BEC.
    pub bec: Controller,
    /// 5/3 valve DPa (configuration 0).
    pub dpa: Valve,
    /// 3/2 brake valve DPf (configuration 1).
    pub dpf: Valve,
    /// Cylinder MPL with brake DF.
    pub mpl: Cylinder,
    /// Piezo compensator SEP.
    pub sep: Piezo,
}

/// The paper system as the master wires it.
pub struct System {
    pub wiring: Wiring,
    pub roles: Roles,
    /// The Gauss-Seidel order of the master (instance indices).
    pub order: Vec<usize>,
}

impl System {
    /// `systems/positioning.ssd` (embedded in the master), its FMUs in
    /// `fmu_dir`, with `sets` as the master's `--set`.
    pub fn positioning(fmu_dir: &Path, sets: &[(String, String)]) -> Result<Self, Error> {
        let system =
            SystemDescription::positioning(fmu_dir).map_err(|e| Error::new(e.to_string()))?;
        Self::of(&system, fmu_dir, sets)
    }

    /// Any system whose annotation names the five roles and whose
    /// connections are the plant's couplings ([`plant::COUPLINGS`]).
    pub fn of(
        system: &SystemDescription,
        fmu_dir: &Path,
        sets: &[(String, String)],
    ) -> Result<Self, Error> {
        let roles = Roles::of(system)
            .map_err(|e| Error::new(e.to_string()))?
            .ok_or_else(|| {
                Error::new(format!(
                    "system {}: no org.pneutronic.paper annotation: the reference does not know which instance is which",
                    system.name
                ))
            })?;
        let wiring = wire(system, Some(fmu_dir), sets).map_err(|e| Error::new(e.to_string()))?;
        let (order, _) = gauss_seidel_order(&wiring);
        let s = Self {
            wiring,
            roles,
            order,
        };
        plant::check_couplings(&s)?;
        Ok(s)
    }

    /// The instance of `role` ("controller", "valve", "brake", "cylinder",
    /// "piezo").
    pub fn instance(&self, role: &str) -> Result<usize, Error> {
        let name = self
            .roles
            .named()
            .into_iter()
            .find(|(r, _)| *r == role)
            .map(|(_, n)| n)
            .ok_or_else(|| {
                Error::new(format!(
                    "the org.pneutronic.paper annotation names no {role}"
                ))
            })?;
        self.wiring
            .instance(name)
            .ok_or_else(|| Error::new(format!("{role}: no instance called '{name}'")))
    }

    /// `instance.variable` of a connection end.
    pub fn name(&self, r: VarRef) -> String {
        self.wiring.name(r)
    }
}

/// The master's initialization (`Simulation::initialize`), with models in
/// place of FMUs: every setting in the wiring's order, then in
/// initialization mode the connected outputs read in the Gauss-Seidel
/// order, then passes that set each instance's connected inputs and read
/// its outputs until no output changes, then the last `initialize` of
/// exiting initialization mode. As in an FMU, a read recomputes the
/// initial values (validate, then initialize) only if a value was set
/// since.
fn initialize(
    system: &System,
    parts: &mut [Box<dyn Part>],
    cx: &StepContext,
    t0: f64,
) -> Result<(), Error> {
    let w = &system.wiring;
    let n = w.nodes.len();
    let fail = |i: usize, e: String| Error::new(format!("{}: {e}", w.nodes[i].name));
    for s in &w.settings {
        parts[s.var.instance]
            .set(w.var(s.var).value_reference, &s.value)
            .map_err(|e| fail(s.var.instance, e))?;
    }
    let refresh = |parts: &mut [Box<dyn Part>], i: usize| -> Result<(), Error> {
        parts[i].validate().map_err(|e| fail(i, e.to_string()))?;
        parts[i]
            .initialize(cx, t0)
            .map_err(|e| fail(i, format!("initialization failed: {e}")))
    };
    let has_outputs: Vec<bool> = (0..n)
        .map(|i| w.links.iter().any(|l| l.from.instance == i))
        .collect();
    let read = |parts: &[Box<dyn Part>], r: VarRef| {
        parts[r.instance]
            .get(w.var(r).value_reference)
            .ok_or_else(|| fail(r.instance, format!("cannot read {}", w.name(r))))
    };
    let mut dirty = vec![true; n];
    let mut pool: Vec<Option<Typed>> = vec![None; w.links.len()];
    // pool[k]: the value of links[k].from as last read
    let read_outputs = |parts: &mut [Box<dyn Part>],
                        dirty: &mut [bool],
                        pool: &mut [Option<Typed>],
                        i: usize|
     -> Result<(), Error> {
        if !has_outputs[i] {
            return Ok(());
        }
        if dirty[i] {
            refresh(parts, i)?;
            dirty[i] = false;
        }
        for (k, l) in w
            .links
            .iter()
            .enumerate()
            .filter(|(_, l)| l.from.instance == i)
        {
            pool[k] = Some(read(parts, l.from)?);
        }
        Ok(())
    };
    for &i in &system.order {
        read_outputs(parts, &mut dirty, &mut pool, i)?;
    }
    let bits = |pool: &[Option<Typed>]| -> Vec<Option<u64>> {
        pool.iter()
            .map(|v| match v {
                Some(Typed::Real(x)) => Some(x.to_bits()),
                Some(Typed::Integer(i)) => Some(*i as u64),
                Some(Typed::Boolean(b)) => Some(*b as u64),
                _ => None,
            })
            .collect()
    };
    let passes = n + 2;
    let mut settled = false;
    for _ in 0..passes {
        let before = bits(&pool);
        for &i in &system.order {
            let inputs: Vec<usize> = (0..w.links.len())
                .filter(|&k| w.links[k].to.instance == i)
                .collect();
            if !inputs.is_empty() {
                for k in inputs {
                    let l = &w.links[k];
                    let value = pool[k]
                        .clone()
                        .ok_or_else(|| fail(i, format!("{} has no value", l.label)))?;
                    parts[i]
                        .set(w.var(l.to).value_reference, &value)
                        .map_err(|e| fail(i, e))?;
                }
                dirty[i] = true;
            }
            read_outputs(parts, &mut dirty, &mut pool, i)?;
        }
        if bits(&pool) == before {
            settled = true;
            break;
        }
    }
    if !settled {
        return Err(Error::new(format!(
            "initialization: the connected outputs still change after {passes} passes through the connections"
        )));
    }
    for i in 0..n {
        refresh(parts, i)?;
    }
    Ok(())
}

impl Fmus {
    /// The instances of `system` at their start values, given the values
    /// the wiring sets and initialized as the master initializes the FMUs
    /// (tolerance and start time of `cx` and `t0`).
    pub fn initialized(system: &System, cx: &StepContext, t0: f64) -> Result<Self, Error> {
        let w = &system.wiring;
        let mut parts: Vec<Box<dyn Part>> = Vec::new();
        for node in &w.nodes {
            let id = &node.fmu.co_simulation.model_identifier;
            let part = part_of(id).ok_or_else(|| {
                Error::new(format!(
                    "{}: its FMU {id} is none of the model crates the reference links (controller, valve, cylinder, piezo)",
                    node.name
                ))
            })?;
            parts.push(part);
        }
        // The FMU's value references must name the same variables in the
        // model crate linked here (else dist/ is from other sources).
        let used = w
            .settings
            .iter()
            .map(|s| s.var)
            .chain(w.links.iter().flat_map(|l| [l.from, l.to]));
        for r in used {
            let v = w.var(r);
            if parts[r.instance].name(v.value_reference) != Some(v.name.as_str()) {
                return Err(Error::new(format!(
                    "{}: value reference {} is '{}' in the FMU but {:?} in the model crate: rebuild the FMUs (cargo xtask dist)",
                    w.nodes[r.instance].name,
                    v.value_reference,
                    v.name,
                    parts[r.instance].name(v.value_reference)
                )));
            }
        }
        initialize(system, &mut parts, cx, t0)?;
        let mut parts: Vec<Option<Box<dyn Part>>> = parts.into_iter().map(Some).collect();
        let mut take = |role: &str| -> Result<Box<dyn Any>, Error> {
            let i = system.instance(role)?;
            parts[i].take().map(|p| p.into_any()).ok_or_else(|| {
                Error::new(format!(
                    "{role}: instance {} has two roles",
                    w.nodes[i].name
                ))
            })
        };
        fn typed<T: 'static>(role: &str, b: Box<dyn Any>) -> Result<T, Error> {
            b.downcast::<T>().map(|b| *b).map_err(|_| {
                Error::new(format!(
                    "the {role} is not a {} FMU",
                    std::any::type_name::<T>()
                        .rsplit("::")
                        .next()
                        .unwrap_or("?")
                ))
            })
        }
        Ok(Self {
            bec: typed("controller", take("controller")?)?,
            dpa: typed("valve", take("valve")?)?,
            dpf: typed("brake", take("brake")?)?,
            mpl: typed("cylinder", take("cylinder")?)?,
            sep: typed("piezo", take("piezo")?)?,
        })
    }
}
