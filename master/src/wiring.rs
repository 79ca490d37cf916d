//! From a system description to something runnable: every instance's FMU
//! loaded, every connection and parameter resolved to a value reference of
//! the right type and causality. All the checks of a system happen here,
//! before anything is instantiated, and each error names the connection,
//! instance and variable at fault.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use fmi2::model_description::{Causality, Initial, ScalarVariable, Variability, VariableKind};

use crate::graph::SamplePeriod;
use crate::import::{kind_of, Fmu};
use crate::system::{LinearTransformation, SystemDescription, Value};
use crate::Error;

/// One variable of one instance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct VarRef {
    pub instance: usize,
    /// Index in the FMU's ModelVariables.
    pub index: usize,
}

/// A component with its loaded FMU.
#[derive(Debug)]
pub struct Node {
    pub name: String,
    pub fmu: Arc<Fmu>,
    pub step_multiple: u32,
    pub sample_period: Option<SamplePeriod>,
}

/// A resolved connection; `kind` is the same at both ends.
#[derive(Debug, Clone)]
pub struct Link {
    pub from: VarRef,
    pub to: VarRef,
    pub kind: VariableKind,
    /// `a.y -> b.u`, for messages.
    pub label: String,
    /// The input gets `factor · output + offset` (Real only).
    pub linear: Option<LinearTransformation>,
}

/// A value to set before initialization, parsed to the variable's type.
#[derive(Debug, Clone, PartialEq)]
pub enum Typed {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl std::fmt::Display for Typed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Typed::Real(x) => write!(f, "{x}"),
            Typed::Integer(i) => write!(f, "{i}"),
            Typed::Boolean(b) => write!(f, "{b}"),
            Typed::String(s) => write!(f, "{s:?}"),
        }
    }
}

#[derive(Debug, Clone)]
pub struct Setting {
    pub var: VarRef,
    pub value: Typed,
}

/// The system, checked and resolved.
#[derive(Debug)]
pub struct Wiring {
    pub nodes: Vec<Node>,
    pub links: Vec<Link>,
    /// In application order (system bindings, component bindings, --set).
    pub settings: Vec<Setting>,
    /// Unconnected inputs and similar: the run goes on.
    pub warnings: Vec<String>,
}

impl Wiring {
    pub fn var(&self, r: VarRef) -> &ScalarVariable {
        &self.nodes[r.instance].fmu.variables()[r.index]
    }

    /// `instance.variable`.
    pub fn name(&self, r: VarRef) -> String {
        format!("{}.{}", self.nodes[r.instance].name, self.var(r).name)
    }

    pub fn instance(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }

    /// Resolve `instance.variable` (the first `.` separates them, so
    /// variable names may contain dots).
    pub fn lookup(&self, full: &str, context: &str) -> Result<VarRef, Error> {
        let Some((inst, var)) = full.split_once('.') else {
            return Err(Error::system(format!(
                "{context}: '{full}' is not of the form instance.variable"
            )));
        };
        self.lookup_in(inst, var, context)
    }

    fn lookup_in(&self, inst: &str, var: &str, context: &str) -> Result<VarRef, Error> {
        let Some(i) = self.instance(inst) else {
            let known: Vec<_> = self.nodes.iter().map(|n| n.name.as_str()).collect();
            return Err(Error::system(format!(
                "{context}: no instance called '{inst}' (instances: {})",
                known.join(", ")
            )));
        };
        let fmu = &self.nodes[i].fmu;
        match fmu.variable(var) {
            Some((index, _)) => Ok(VarRef { instance: i, index }),
            None => Err(Error::system(format!(
                "{context}: instance {inst} ({}) has no variable '{var}'",
                fmu.path
                    .file_name()
                    .map(|f| f.to_string_lossy().into_owned())
                    .unwrap_or_default()
            ))),
        }
    }
}

fn kind_name(k: VariableKind) -> &'static str {
    match k {
        VariableKind::Real => "Real",
        VariableKind::Integer => "Integer",
        VariableKind::Boolean => "Boolean",
        VariableKind::String => "String",
        VariableKind::Enumeration => "Enumeration",
    }
}

/// "an input", "a parameter", ...
fn a_causality(c: Causality) -> String {
    let name = causality_name(c);
    let article = if name.starts_with(['i', 'o']) {
        "an"
    } else {
        "a"
    };
    format!("{article} {name}")
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

/// Integer and Enumeration travel as the same C type.
fn same_c_type(a: VariableKind, b: VariableKind) -> bool {
    let norm = |k| {
        if k == VariableKind::Enumeration {
            VariableKind::Integer
        } else {
            k
        }
    };
    norm(a) == norm(b)
}

/// A component's `samplePeriod`: seconds (finite, > 0), or the name of a
/// Real parameter of its FMU.
fn sample_period(component: &str, fmu: &Fmu, text: &str) -> Result<SamplePeriod, Error> {
    let context = format!("component {component}: samplePeriod \"{text}\"");
    if let Ok(seconds) = text.parse::<f64>() {
        return if seconds.is_finite() && seconds > 0.0 {
            Ok(SamplePeriod::Seconds(seconds))
        } else {
            Err(Error::system(format!(
                "{context}: a sample period must be a finite number of seconds > 0"
            )))
        };
    }
    let Some((_, v)) = fmu.variable(text) else {
        return Err(Error::system(format!(
            "{context}: not a number of seconds, and the FMU has no variable '{text}'"
        )));
    };
    if kind_of(v) != VariableKind::Real
        || !matches!(
            v.causality,
            Causality::Parameter | Causality::CalculatedParameter
        )
    {
        return Err(Error::system(format!(
            "{context}: variable {text} is a {} {}, the sample period must be a Real parameter",
            kind_name(kind_of(v)),
            causality_name(v.causality)
        )));
    }
    Ok(SamplePeriod::Parameter {
        vr: v.value_reference,
        label: format!("{component}.{text}"),
    })
}

/// Load the FMUs (each file once) and resolve everything.
pub fn wire(
    system: &SystemDescription,
    fmu_dir: Option<&Path>,
    sets: &[(String, String)],
) -> Result<Wiring, Error> {
    if system.components.is_empty() {
        return Err(Error::system(format!(
            "system {}: it has no components",
            system.name
        )));
    }
    let mut loaded: HashMap<PathBuf, Arc<Fmu>> = HashMap::new();
    let mut nodes = Vec::new();
    for c in &system.components {
        let path = system.resolve_source(c, fmu_dir)?;
        let key = path.canonicalize().unwrap_or_else(|_| path.clone());
        let fmu = match loaded.get(&key) {
            Some(f) => f.clone(),
            None => {
                let f = Arc::new(Fmu::open(&path)?);
                loaded.insert(key, f.clone());
                f
            }
        };
        let sample_period = match &c.sample_period {
            Some(text) => Some(sample_period(&c.name, &fmu, text)?),
            None => None,
        };
        nodes.push(Node {
            name: c.name.clone(),
            fmu,
            step_multiple: c.step_multiple,
            sample_period,
        });
    }
    let mut w = Wiring {
        nodes,
        links: Vec::new(),
        settings: Vec::new(),
        warnings: Vec::new(),
    };

    check_connectors(system, &w)?;

    for c in &system.connections {
        let label = c.to_string();
        let context = format!("connection {label}");
        let from = w.lookup_in(&c.start_element, &c.start_connector, &context)?;
        let to = w.lookup_in(&c.end_element, &c.end_connector, &context)?;
        let (fv, tv) = (w.var(from), w.var(to));
        if fv.causality != Causality::Output {
            return Err(Error::system(format!(
                "{context}: causality mismatch: {} is {}, a connection must start at an output",
                w.name(from),
                a_causality(fv.causality)
            )));
        }
        if tv.causality != Causality::Input {
            return Err(Error::system(format!(
                "{context}: causality mismatch: {} is {}, a connection must end at an input",
                w.name(to),
                a_causality(tv.causality)
            )));
        }
        let (fk, tk) = (kind_of(fv), kind_of(tv));
        if !same_c_type(fk, tk) {
            return Err(Error::system(format!(
                "{context}: type mismatch: {} is {} but {} is {}",
                w.name(from),
                kind_name(fk),
                w.name(to),
                kind_name(tk)
            )));
        }
        if fk == VariableKind::String {
            return Err(Error::system(format!(
                "{context}: String connections are not supported"
            )));
        }
        if let Some(other) = w.links.iter().find(|l| l.to == to) {
            return Err(Error::system(format!(
                "{context}: input {} is connected twice (also by {})",
                w.name(to),
                other.label
            )));
        }
        if c.linear.is_some() && fk != VariableKind::Real {
            return Err(Error::system(format!(
                "{context}: a LinearTransformation needs Real connectors, and {} is {}",
                w.name(from),
                kind_name(fk)
            )));
        }
        w.links.push(Link {
            from,
            to,
            kind: tk,
            label,
            linear: c.linear,
        });
    }

    // Inputs left open keep their start values: a warning, not an error.
    for (i, n) in w.nodes.iter().enumerate() {
        for (index, v) in n.fmu.variables().iter().enumerate() {
            if v.causality == Causality::Input
                && !w
                    .links
                    .iter()
                    .any(|l| l.to == VarRef { instance: i, index })
            {
                let start = match kind_of(v) {
                    VariableKind::Real => {
                        v.real.as_ref().and_then(|r| r.start).map(|x| x.to_string())
                    }
                    VariableKind::Integer => v
                        .integer
                        .as_ref()
                        .and_then(|r| r.start)
                        .map(|x| x.to_string()),
                    VariableKind::Boolean => v
                        .boolean
                        .as_ref()
                        .and_then(|r| r.start)
                        .map(|x| x.to_string()),
                    VariableKind::String => v.string.as_ref().and_then(|r| r.start.clone()),
                    VariableKind::Enumeration => v
                        .enumeration
                        .as_ref()
                        .and_then(|r| r.start)
                        .map(|x| x.to_string()),
                };
                let set = sets
                    .iter()
                    .any(|(name, _)| *name == format!("{}.{}", n.name, v.name));
                if !set {
                    w.warnings.push(format!(
                        "input {}.{} is not connected: its start value {} is used",
                        n.name,
                        v.name,
                        start.unwrap_or_else(|| "(none given)".into())
                    ));
                }
            }
        }
    }

    // Parameter values: system level (instance.variable), then each
    // component's own, then the command line (the last word).
    let mut values: Vec<(VarRef, Value, String)> = Vec::new();
    for p in &system.parameters {
        let context = format!("parameter binding of {} ({})", p.name, p.origin);
        values.push((w.lookup(&p.name, &context)?, p.value.clone(), context));
    }
    for c in &system.components {
        for p in &c.parameters {
            let context = format!("parameter binding of {}.{} ({})", c.name, p.name, p.origin);
            values.push((
                w.lookup_in(&c.name, &p.name, &context)?,
                p.value.clone(),
                context,
            ));
        }
    }
    for (name, text) in sets {
        let context = format!("--set {name}={text}");
        values.push((
            w.lookup(name, &context)?,
            Value::Text(text.clone()),
            context,
        ));
    }
    for (var, value, context) in values {
        let v = w.var(var).clone();
        check_settable(&v, &w.name(var), &context)?;
        if w.links.iter().any(|l| l.to == var) {
            let warning = format!(
                "{context}: {} is connected, so this value holds only until the connection sets it",
                w.name(var)
            );
            w.warnings.push(warning);
        }
        let value = typed(kind_of(&v), &value).map_err(|why| {
            Error::system(format!(
                "{context}: {why} for {} ({})",
                w.name(var),
                kind_name(kind_of(&v))
            ))
        })?;
        w.settings.push(Setting { var, value });
    }
    Ok(w)
}

/// May this variable be given a value before initialization (FMI 2.0,
/// 2.2.7: variability not constant, initial exact or approx)?
fn check_settable(v: &ScalarVariable, name: &str, context: &str) -> Result<(), Error> {
    let refuse = |why: String| {
        Err(Error::system(format!(
            "{context}: {name} cannot be set: {why}"
        )))
    };
    if v.variability == Variability::Constant {
        return refuse("it is a constant".into());
    }
    match v.causality {
        Causality::Parameter | Causality::Input => Ok(()),
        Causality::CalculatedParameter | Causality::Independent => {
            refuse(format!("it is {}", a_causality(v.causality)))
        }
        Causality::Output | Causality::Local => match v.initial {
            Some(Initial::Exact) | Some(Initial::Approx) => Ok(()),
            _ => refuse(format!(
                "it is {} computed by the FMU (initial is not exact or approx)",
                a_causality(v.causality)
            )),
        },
    }
}

fn typed(kind: VariableKind, value: &Value) -> Result<Typed, String> {
    let text_bool = |s: &str| match s.trim() {
        "true" | "1" => Ok(Typed::Boolean(true)),
        "false" | "0" => Ok(Typed::Boolean(false)),
        other => Err(format!("'{other}' is not a Boolean (true, false, 1, 0)")),
    };
    let int = |i: i64| {
        i32::try_from(i)
            .map(Typed::Integer)
            .map_err(|_| format!("{i} does not fit an fmi2Integer"))
    };
    match (kind, value) {
        (VariableKind::Real, Value::Real(x)) => Ok(Typed::Real(*x)),
        (VariableKind::Real, Value::Integer(i)) => Ok(Typed::Real(*i as f64)),
        (VariableKind::Real, Value::Text(s)) => s
            .trim()
            .parse()
            .map(Typed::Real)
            .map_err(|_| format!("'{s}' is not a number")),
        (VariableKind::Integer | VariableKind::Enumeration, Value::Integer(i)) => int(*i),
        (VariableKind::Integer | VariableKind::Enumeration, Value::Text(s)) => s
            .trim()
            .parse::<i64>()
            .map_err(|_| format!("'{s}' is not an integer"))
            .and_then(int),
        (VariableKind::Boolean, Value::Boolean(b)) => Ok(Typed::Boolean(*b)),
        (VariableKind::Boolean, Value::Text(s)) => text_bool(s),
        (VariableKind::String, Value::String(s) | Value::Text(s)) => Ok(Typed::String(s.clone())),
        (_, other) => Err(format!(
            "type mismatch: the value {other} is of another type"
        )),
    }
}

/// Connectors declared in the `.ssd` must exist in the FMU with the same
/// kind and type (SSP 1.0, 5.3.4).
fn check_connectors(system: &SystemDescription, w: &Wiring) -> Result<(), Error> {
    for (i, c) in system.components.iter().enumerate() {
        let fmu = &w.nodes[i].fmu;
        for k in &c.connectors {
            let context = format!("connector {}.{}", c.name, k.name);
            let Some((_, v)) = fmu.variable(&k.name) else {
                return Err(Error::system(format!(
                    "{context}: the FMU of {} has no variable '{}'",
                    c.name, k.name
                )));
            };
            let causality = causality_name(v.causality);
            let a_causality = a_causality(v.causality);
            let kind_ok = match k.kind.as_str() {
                "" | "inout" => true,
                kind => kind == causality,
            };
            if !kind_ok {
                return Err(Error::system(format!(
                    "{context}: causality mismatch: declared {} but the FMU has {a_causality}",
                    k.kind
                )));
            }
            if let Some(t) = &k.type_name {
                let actual = kind_name(kind_of(v));
                if t != actual {
                    return Err(Error::system(format!(
                        "{context}: type mismatch: declared {t} but the FMU has {actual}"
                    )));
                }
            }
        }
    }
    Ok(())
}
