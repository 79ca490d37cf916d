//! What to simulate: instances of FMUs, connections between their
//! variables, parameter values and the default experiment. Read from SSP
//! 1.0 files ([`ssd`]), written back to them ([`mod@write`]); the paper's
//! system is embedded ([`POSITIONING_SSD`], [`SystemDescription::positioning`]).

pub mod annotation;
pub mod ssd;
pub mod write;

use std::path::{Path, PathBuf};

pub use annotation::Annotation;

use crate::Error;

/// The paper's positioning system, `systems/positioning.ssd`: the single
/// source of the default system of `pneutronic run` (sources are resolved
/// in `--fmu-dir`).
pub const POSITIONING_SSD: &str = include_str!("../../../systems/positioning.ssd");

/// A system, as read from an `.ssd`, an `.ssp` or the embedded default.
#[derive(Debug, Default)]
pub struct SystemDescription {
    pub name: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    /// Parameter values bound at system level, named `instance.variable`.
    pub parameters: Vec<ParameterValue>,
    pub experiment: Experiment,
    /// The top system's annotations of every type, raw (see [`annotation`]).
    pub annotations: Vec<Annotation>,
    /// Folder relative to which component sources are resolved.
    pub base_dir: PathBuf,
    /// Every source must stay inside `base_dir`: true for a description
    /// read from an `.ssp` (an archive is untrusted input and must be self
    /// contained), false for a local `.ssd`, whose paths are the user's.
    pub confined: bool,
    /// Where an `.ssp` was unzipped; removed with the description.
    pub(crate) _unpacked: Option<crate::scratch::ScratchDir>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub name: String,
    /// The FMU, as written in the description (`resources/lag.fmu`).
    pub source: String,
    /// Declared connectors (optional in our reading; checked against the
    /// FMU when present).
    pub connectors: Vec<Connector>,
    /// Parameter values bound to this component, named by variable.
    pub parameters: Vec<ParameterValue>,
    /// Steps once every `step_multiple` communication steps (multi-rate).
    pub step_multiple: u32,
    /// Its sample period, as the annotation gives it: seconds, or the name
    /// of the FMU's Real parameter that holds it (resolved by the wiring).
    /// `adaptive` makes every instant t0 + k·period a communication point.
    pub sample_period: Option<String>,
    /// The relative tolerance its instance gets unless the user gives one
    /// (over the FMU's own DefaultExperiment tolerance).
    pub tolerance: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    pub name: String,
    /// SSP kind: input, output, parameter, calculatedParameter, ...
    pub kind: String,
    /// Declared type: Real, Integer, Boolean, String, Enumeration.
    pub type_name: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub start_element: String,
    pub start_connector: String,
    pub end_element: String,
    pub end_connector: String,
    /// `<ssc:LinearTransformation>`: the input gets `factor · output +
    /// offset` (Real connections only).
    pub linear: Option<LinearTransformation>,
}

/// SSP 1.0 `ssc:LinearTransformation` of a Real connection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTransformation {
    pub factor: f64,
    pub offset: f64,
}

impl std::fmt::Display for Connection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}.{} -> {}.{}",
            self.start_element, self.start_connector, self.end_element, self.end_connector
        )
    }
}

/// A value, typed when it comes from an `.ssv`, text when from `--set`
/// (then parsed against the variable's type).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i64),
    Boolean(bool),
    String(String),
    Text(String),
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Value::Real(x) => write!(f, "{x}"),
            Value::Integer(i) => write!(f, "{i}"),
            Value::Boolean(b) => write!(f, "{b}"),
            Value::String(s) | Value::Text(s) => write!(f, "{s}"),
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ParameterValue {
    pub name: String,
    pub value: Value,
    /// Where the value comes from, for messages (`positioning.ssd`,
    /// `resources/lag1.ssv`, `--set`).
    pub origin: String,
}

/// `DefaultExperiment` plus the master settings of our annotation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Experiment {
    pub start_time: Option<f64>,
    pub stop_time: Option<f64>,
    pub step_size: Option<f64>,
    pub output_interval: Option<f64>,
    pub algorithm: Option<String>,
}

impl SystemDescription {
    /// Read an `.ssd` file or an `.ssp` archive, or take an `.fmu` as a
    /// system of its own (by extension; anything else is tried as an
    /// `.ssd`).
    pub fn open(path: &Path) -> Result<Self, Error> {
        let is = |ext: &str| {
            path.extension()
                .is_some_and(|e| e.eq_ignore_ascii_case(ext))
        };
        if is("ssp") {
            ssd::read_ssp(path)
        } else if is("fmu") {
            Self::single_fmu(path)
        } else {
            let xml = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
            let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
            ssd::read_ssd(&xml, &base, &path.display().to_string())
        }
    }

    /// One FMU as a system, as `fmpy simulate` and fmusim run it: a single
    /// instance named after the file's stem, no connections (its inputs
    /// keep their start values), no experiment of its own (the FMU's
    /// DefaultExperiment applies).
    pub fn single_fmu(path: &Path) -> Result<Self, Error> {
        if !path.is_file() {
            return Err(Error::io(
                path,
                std::io::Error::new(std::io::ErrorKind::NotFound, "no such FMU"),
            ));
        }
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .filter(|s| !s.is_empty())
            .ok_or_else(|| {
                Error::system(format!(
                    "{}: an FMU's file name must have a (UTF-8) stem to name its instance",
                    path.display()
                ))
            })?
            .to_string();
        let base = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        let file_name = path
            .file_name()
            .and_then(|s| s.to_str())
            .unwrap_or_default()
            .to_string();
        Ok(SystemDescription {
            name: name.clone(),
            components: vec![Component {
                name,
                source: file_name,
                connectors: Vec::new(),
                parameters: Vec::new(),
                step_multiple: 1,
                sample_period: None,
                tolerance: None,
            }],
            base_dir: base,
            ..SystemDescription::default()
        })
    }

    /// The embedded paper system, its FMUs looked up in `fmu_dir`.
    pub fn positioning(fmu_dir: &Path) -> Result<Self, Error> {
        ssd::read_ssd(
            POSITIONING_SSD,
            fmu_dir,
            "the embedded positioning system (systems/positioning.ssd)",
        )
    }

    /// The raw content of the top system's first annotation of `type_name`.
    pub fn annotation(&self, type_name: &str) -> Option<&str> {
        self.annotations
            .iter()
            .find(|a| a.type_name == type_name)
            .map(|a| a.content.as_str())
    }

    /// Move the system-level values (`instance.variable`) into the
    /// bindings of their components, ahead of each component's own values
    /// (so the component's still win, as when the master applies both).
    /// Not every tool reads system-level bindings (ecos reads only the
    /// components'), so an exported system binds everything there. An
    /// instance name that is no component is an error naming the value.
    pub fn bind_at_components(&mut self) -> Result<(), Error> {
        let moved = self.split_by_component(&self.parameters)?;
        self.parameters.clear();
        for (c, mut values) in self.components.iter_mut().zip(moved) {
            values.append(&mut c.parameters);
            c.parameters = values;
        }
        Ok(())
    }

    /// Bind `values` (`instance.variable`) after every binding the system
    /// has, at system or component level, so that they win over all of
    /// them: what a value the user names on the command line (a scenario)
    /// must do, also on a system whose file binds everything at its
    /// components (an exported `.ssp`). An instance name that is no
    /// component is an error naming the value; nothing is bound then.
    pub fn bind_over_all(&mut self, values: &[ParameterValue]) -> Result<(), Error> {
        let per_component = self.split_by_component(values)?;
        self.bind_at_components()?;
        for (c, mut values) in self.components.iter_mut().zip(per_component) {
            c.parameters.append(&mut values);
        }
        Ok(())
    }

    /// `values` (`instance.variable`) per component, named by variable,
    /// in their order.
    fn split_by_component(
        &self,
        values: &[ParameterValue],
    ) -> Result<Vec<Vec<ParameterValue>>, Error> {
        let mut split: Vec<Vec<ParameterValue>> = vec![Vec::new(); self.components.len()];
        for p in values {
            // The longest matching name: components `a` and `a.b` may
            // both exist (SSP names may contain dots).
            let found = self
                .components
                .iter()
                .enumerate()
                .filter(|(_, c)| {
                    p.name
                        .strip_prefix(c.name.as_str())
                        .is_some_and(|rest| rest.len() > 1 && rest.starts_with('.'))
                })
                .max_by_key(|(_, c)| c.name.len())
                .map(|(i, _)| i);
            let Some(i) = found else {
                return Err(Error::system(format!(
                    "parameter {} ({}): no component is called {}",
                    p.name,
                    p.origin,
                    p.name.split('.').next().unwrap_or_default()
                )));
            };
            let variable = p.name[self.components[i].name.len() + 1..].to_string();
            split[i].push(ParameterValue {
                name: variable,
                ..p.clone()
            });
        }
        Ok(split)
    }

    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    /// Where the FMU of `component` is: its source relative to the
    /// description's folder, else a file of the same name in `fmu_dir`.
    pub fn resolve_source(
        &self,
        component: &Component,
        fmu_dir: Option<&Path>,
    ) -> Result<PathBuf, Error> {
        let source = component
            .source
            .strip_prefix("file:")
            .unwrap_or(&component.source);
        let direct = if self.confined {
            crate::archive::resolve_inside(&self.base_dir, source).map_err(|e| {
                Error::fmu(
                    Path::new(source),
                    format!("FMU of instance {}: {e}", component.name),
                )
            })?
        } else {
            self.base_dir.join(source)
        };
        if direct.is_file() {
            return Ok(direct);
        }
        let mut looked = vec![direct.display().to_string()];
        if let (Some(dir), Some(file_name)) = (fmu_dir, Path::new(source).file_name()) {
            let in_dir = dir.join(file_name);
            if in_dir.is_file() {
                return Ok(in_dir);
            }
            looked.push(in_dir.display().to_string());
        }
        Err(Error::fmu(
            Path::new(source),
            format!(
                "FMU of instance {} not found (looked for {}); build the FMUs with `cargo xtask dist` or pass --fmu-dir",
                component.name,
                looked.join(" and ")
            ),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Components `a` and `ab` (one a prefix of the other's name), a
    /// value of each bound at component level and three at system level.
    const SSD: &str = r#"<ssd:SystemStructureDescription version="1.0" name="s" xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="s">
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
      <ssv:Parameter name="ab.k"><ssv:Real value="3"/></ssv:Parameter>
      <ssv:Parameter name="a.k"><ssv:Real value="1"/></ssv:Parameter>
      <ssv:Parameter name="a.x.y"><ssv:Integer value="7"/></ssv:Parameter>
    </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="a" source="a.fmu"><ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="k"><ssv:Real value="2"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings></ssd:Component>
      <ssd:Component name="ab" source="ab.fmu"/>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>"#;

    fn named(values: &[ParameterValue]) -> Vec<(&str, Value)> {
        values
            .iter()
            .map(|p| (p.name.as_str(), p.value.clone()))
            .collect()
    }

    #[test]
    fn system_values_move_to_their_components_ahead_of_the_components_own() {
        let mut s = ssd::read_ssd(SSD, Path::new("."), "s.ssd").unwrap();
        s.bind_at_components().unwrap();
        assert!(s.parameters.is_empty());
        // The component's own k = 2 comes last, so it still wins over the
        // system's a.k = 1, as when the master applies both levels.
        assert_eq!(
            named(&s.components[0].parameters),
            [
                ("k", Value::Real(1.0)),
                ("x.y", Value::Integer(7)),
                ("k", Value::Real(2.0))
            ]
        );
        assert_eq!(
            named(&s.components[1].parameters),
            [("k", Value::Real(3.0))]
        );
    }

    #[test]
    fn a_system_value_of_no_component_is_an_error_naming_it() {
        let mut s = ssd::read_ssd(
            &SSD.replace("name=\"ab.k\"", "name=\"c.k\""),
            Path::new("."),
            "s.ssd",
        )
        .unwrap();
        let e = s.bind_at_components().unwrap_err().to_string();
        assert!(
            e.contains("parameter c.k (s.ssd): no component is called c"),
            "{e}"
        );
        // Nothing was moved.
        assert_eq!(s.parameters.len(), 3);
        assert_eq!(s.components[0].parameters.len(), 1);
    }

    #[test]
    fn values_bound_over_all_win_over_both_levels() {
        let mut s = ssd::read_ssd(SSD, Path::new("."), "s.ssd").unwrap();
        let scenario = [ParameterValue {
            name: "a.k".into(),
            value: Value::Real(9.0),
            origin: "scenario.ssv".into(),
        }];
        s.bind_over_all(&scenario).unwrap();
        assert!(s.parameters.is_empty());
        let a = named(&s.components[0].parameters);
        // The scenario's k = 9 is last: it wins over the component's own
        // k = 2 and the system's a.k = 1.
        assert_eq!(a.last(), Some(&("k", Value::Real(9.0))));
        assert_eq!(a.len(), 4);
        let e = s
            .bind_over_all(&[ParameterValue {
                name: "zz.k".into(),
                ..scenario[0].clone()
            }])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("parameter zz.k (scenario.ssv): no component is called zz"),
            "{e}"
        );
        assert_eq!(
            s.components[0].parameters.len(),
            4,
            "bound something on an error"
        );
    }
}
