//! The paper's two scenarios as SSP parameter sets: `systems/paper-
//! experiment.ssv` (section 4) and `systems/paper-simulation.ssv` (section
//! 3), embedded here so that the CLI and any other SSP tool read the very
//! same file (one source of truth). They are bound at system level, as an
//! SSP tool does with `<ssd:ParameterBinding source="paper-….ssv"/>` in
//! the top system: parameter names are `instance.variable`.

use pneutronic::system::ssd::read_ssv;
use pneutronic::Error;
use pneutronic::SystemDescription;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scenario {
    /// Section 4: y_p = 250 mm, y_r = 200 mm, y_f,0 = 220 mm, eps_p = 1 mm,
    /// transducer 0.025 mm, friction on (the default of `pneutronic run`).
    PaperExperiment,
    /// Section 3: y_p = 250 mm, eps_p = 0.25 mm, eps_piezo = 0.1 mm, the
    /// idealised cylinder without friction.
    PaperSimulation,
}

impl Scenario {
    pub const ALL: [Scenario; 2] = [Scenario::PaperExperiment, Scenario::PaperSimulation];

    /// The scenario of a name (see [`Self::name`]).
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The name, also the stem of its `.ssv` file.
    pub fn name(self) -> &'static str {
        match self {
            Scenario::PaperExperiment => "paper-experiment",
            Scenario::PaperSimulation => "paper-simulation",
        }
    }

    /// The text of the scenario's `.ssv` file.
    pub fn ssv(self) -> &'static str {
        match self {
            Scenario::PaperExperiment => include_str!("../../systems/paper-experiment.ssv"),
            Scenario::PaperSimulation => include_str!("../../systems/paper-simulation.ssv"),
        }
    }

    /// The file, as named in messages and in the report.
    pub fn file(self) -> String {
        format!("systems/{}.ssv", self.name())
    }

    /// Bind the scenario to `system` after every binding the system
    /// already has, at system or component level, so that the scenario
    /// wins over all of them (also over an exported `.ssp`, which binds
    /// everything at its components); `--set` still wins over the
    /// scenario. The system's values end up at its components.
    pub fn apply(self, system: &mut SystemDescription) -> Result<(), Error> {
        system.bind_over_all(&read_ssv(self.ssv(), &self.file())?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pneutronic::system::Value;

    fn value(s: Scenario, name: &str) -> Value {
        read_ssv(s.ssv(), "test")
            .unwrap()
            .into_iter()
            .rev()
            .find(|p| p.name == name)
            .unwrap_or_else(|| panic!("{} has no {name}", s.name()))
            .value
    }

    #[test]
    fn names_parse_back_and_unknown_ones_do_not() {
        for s in Scenario::ALL {
            assert_eq!(Scenario::parse(s.name()), Some(s));
        }
        assert_eq!(Scenario::parse("paper"), None);
    }

    #[test]
    fn the_experiment_is_section_4() {
        let s = Scenario::PaperExperiment;
        assert_eq!(value(s, "bec.y_p"), Value::Real(0.25));
        assert_eq!(value(s, "bec.y_r"), Value::Real(0.2));
        assert_eq!(value(s, "bec.y_f0"), Value::Real(0.22));
        assert_eq!(value(s, "bec.eps_p"), Value::Real(1e-3));
        assert_eq!(value(s, "bec.resolution"), Value::Real(0.025e-3));
        assert_eq!(value(s, "mpl.friction_on"), Value::Boolean(true));
    }

    #[test]
    fn the_simulation_is_section_3_without_friction() {
        let s = Scenario::PaperSimulation;
        assert_eq!(value(s, "bec.y_p"), Value::Real(0.25));
        assert_eq!(value(s, "bec.eps_p"), Value::Real(0.25e-3));
        assert_eq!(value(s, "bec.eps_piezo"), Value::Real(0.1e-3));
        assert_eq!(value(s, "mpl.friction_on"), Value::Boolean(false));
    }

    #[test]
    fn a_scenario_wins_over_the_values_a_file_binds_at_its_components() {
        // An exported system: every value bound at the components, among
        // them the experiment's friction on.
        let mut system = SystemDescription::positioning(std::path::Path::new("dist")).unwrap();
        Scenario::PaperExperiment.apply(&mut system).unwrap();
        Scenario::PaperSimulation.apply(&mut system).unwrap();
        assert!(system.parameters.is_empty());
        let mpl = system.component("mpl").unwrap();
        let last = mpl
            .parameters
            .iter()
            .rev()
            .find(|p| p.name == "friction_on")
            .unwrap();
        assert_eq!(last.value, Value::Boolean(false));
        assert_eq!(last.origin, "systems/paper-simulation.ssv");
        // The system's own component values are kept ahead of it.
        let dpf = system.component("dpf").unwrap();
        assert_eq!(dpf.parameters[0].name, "configuration");
    }
}
