//! `pneutronic export-ssp`: the paper's system and its FMUs as one `.ssp`
//! that other SSP tools run as they find it.
//!
//! Portability, from what the tools' sources do:
//! - ecos reads only the components' bindings, ignores a binding's
//!   `prefix`, and applies only the sets of the one name given with
//!   `--parameterSet`. So every value (the scenario's too, which we bind at
//!   system level) is bound at its component, and every component's set
//!   has the same name: the scenario's. One `--parameterSet NAME` then
//!   applies all of it.
//! - libcosim and our master apply every binding they find, so exactly one
//!   scenario is bound; the others are packed as
//!   `resources/<scenario>.ssv` (names `instance.variable`) for a tool or a
//!   user that binds one at system level instead.

use std::path::{Path, PathBuf};

use pneutronic::system::write::{to_ssd_with_set_name, write_ssp_with_texts};
use pneutronic::{Error, SystemDescription};
use pneutronic_paper::Scenario;

/// Where a scenario's `.ssv` is packed in the archive.
pub fn packed_ssv(scenario: Scenario) -> String {
    format!("resources/{}.ssv", scenario.name())
}

/// The `SystemStructure.ssd` of the export: the paper's system with
/// `scenario` bound at the components, in sets named after it.
pub fn exported_ssd(mut system: SystemDescription, scenario: Scenario) -> Result<String, Error> {
    scenario.apply(&mut system)?;
    system.bind_at_components()?;
    Ok(to_ssd_with_set_name(&system, scenario.name()))
}

/// Write `output`: the description with `scenario` bound, every scenario's
/// `.ssv`, and the FMUs found in `fmu_dir`.
pub fn export_ssp(fmu_dir: &Path, output: &Path, scenario: Scenario) -> Result<(), Error> {
    let ssd = exported_ssd(SystemDescription::positioning(fmu_dir)?, scenario)?;
    let system = SystemDescription::positioning(fmu_dir)?;
    let mut files: Vec<(String, PathBuf)> = Vec::new();
    for c in &system.components {
        if files.iter().any(|(name, _)| *name == c.source) {
            continue;
        }
        files.push((c.source.clone(), system.resolve_source(c, Some(fmu_dir))?));
    }
    let refs: Vec<(String, &Path)> = files
        .iter()
        .map(|(n, p)| (n.clone(), p.as_path()))
        .collect();
    let texts: Vec<(String, &str)> = Scenario::ALL
        .into_iter()
        .map(|s| (packed_ssv(s), s.ssv()))
        .collect();
    write_ssp_with_texts(output, &ssd, &texts, &refs)?;
    eprintln!(
        "wrote {} ({} FMUs; scenario {name} bound, in parameter sets named {name}; {} scenarios packed)",
        output.display(),
        files.len(),
        texts.len(),
        name = scenario.name(),
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneutronic::system::ssd::read_ssd;
    use pneutronic::system::Value;

    fn value(system: &SystemDescription, instance: &str, name: &str) -> Option<Value> {
        system
            .component(instance)?
            .parameters
            .iter()
            .rev()
            .find(|p| p.name == name)
            .map(|p| p.value.clone())
    }

    #[test]
    fn the_chosen_scenario_is_bound_at_the_components_under_its_name() {
        let positioning = || SystemDescription::positioning(Path::new("dist")).unwrap();
        for scenario in Scenario::ALL {
            let text = exported_ssd(positioning(), scenario).unwrap();
            let back = read_ssd(&text, Path::new("dist"), "exported").unwrap();
            assert!(back.parameters.is_empty(), "{}", scenario.name());
            // Every set has the scenario's name, so that one ecos
            // --parameterSet applies them all.
            let sets = text.matches("<ssv:ParameterSet ").count();
            let named = text
                .matches(&format!(
                    r#"<ssv:ParameterSet version="1.0" name="{}">"#,
                    scenario.name()
                ))
                .count();
            assert_eq!((sets, named), (4, 4), "{}", scenario.name());
            // The system's own values stay ...
            assert_eq!(value(&back, "mpl", "y_start"), Some(Value::Real(0.2)));
            assert_eq!(
                value(&back, "dpf", "configuration"),
                Some(Value::Integer(1))
            );
        }
        // ... and the scenario's are its own: section 3's eps_p = 0.25 mm
        // without friction, section 4's 1 mm with friction.
        let sim = read_ssd(
            &exported_ssd(positioning(), Scenario::PaperSimulation).unwrap(),
            Path::new("dist"),
            "exported",
        )
        .unwrap();
        assert_eq!(value(&sim, "bec", "eps_p"), Some(Value::Real(0.25e-3)));
        assert_eq!(
            value(&sim, "mpl", "friction_on"),
            Some(Value::Boolean(false))
        );
        let exp = read_ssd(
            &exported_ssd(positioning(), Scenario::PaperExperiment).unwrap(),
            Path::new("dist"),
            "exported",
        )
        .unwrap();
        assert_eq!(value(&exp, "bec", "eps_p"), Some(Value::Real(1e-3)));
        assert_eq!(
            value(&exp, "mpl", "friction_on"),
            Some(Value::Boolean(true))
        );
    }

    #[test]
    fn every_scenario_is_packed_under_resources() {
        let names: Vec<String> = Scenario::ALL.into_iter().map(packed_ssv).collect();
        assert_eq!(
            names,
            [
                "resources/paper-experiment.ssv",
                "resources/paper-simulation.ssv"
            ]
        );
    }
}
