//! How a system opts into the paper layer: an `org.pneutronic.paper`
//! annotation on its top `<ssd:System>` that names the instance playing
//! each part of the paper's positioning system, e.g.
//!
//! ```xml
//! <ssc:Annotation type="org.pneutronic.paper">
//!   <Roles controller="bec" valve="dpa" brake="dpf" cylinder="mpl" piezo="sep"/>
//! </ssc:Annotation>
//! ```
//!
//! An annotation, not a scenario file: which instance is which is a fact
//! of the system's structure, so it travels with the `.ssd` (also inside
//! an `.ssp`), and SSP tools that do not know the type skip it. A scenario
//! (`.ssv`) only sets values and can be applied to any system. Only the
//! controller is required; the other roles add figures (valve: Fig. 11,
//! piezo: Fig. 18), the slide's trace (cylinder) and report rows, and the
//! monolithic reference needs all five.

use serde::Deserialize;

use pneutronic::{Error, SystemDescription};

/// The annotation's `type`.
pub const ANNOTATION_TYPE: &str = "org.pneutronic.paper";

/// Instance names, by role. An unknown attribute is refused: a misspelt
/// role would otherwise silently drop a figure.
#[derive(Debug, Clone, PartialEq, Eq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Roles {
    /// The controller BEC (phases, trials, y_f, the commands).
    #[serde(rename = "@controller")]
    pub controller: String,
    /// The 5/3 valve DPa driving the cylinder's chambers.
    #[serde(rename = "@valve", default)]
    pub valve: Option<String>,
    /// The 3/2 valve DPf of the brake.
    #[serde(rename = "@brake", default)]
    pub brake: Option<String>,
    /// The cylinder MPL (the slide).
    #[serde(rename = "@cylinder", default)]
    pub cylinder: Option<String>,
    /// The piezo compensator SEP (the load).
    #[serde(rename = "@piezo", default)]
    pub piezo: Option<String>,
}

#[derive(Deserialize)]
struct Content {
    #[serde(rename = "Roles")]
    roles: Roles,
}

impl Roles {
    /// The roles `system` declares; `None` when it does not opt in.
    pub fn of(system: &SystemDescription) -> Result<Option<Self>, Error> {
        let Some(xml) = system.annotation(ANNOTATION_TYPE) else {
            return Ok(None);
        };
        let what = || format!("system {}: the {ANNOTATION_TYPE} annotation", system.name);
        let Content { roles } = quick_xml::de::from_str(&format!("<a>{xml}</a>")).map_err(|e| {
            Error::system(format!(
                "{}: expected <Roles controller=\"...\" valve=\"...\" brake=\"...\" cylinder=\"...\" piezo=\"...\"/>: {e}",
                what()
            ))
        })?;
        for (role, name) in roles.named() {
            if system.component(name).is_none() {
                let known: Vec<&str> = system.components.iter().map(|c| c.name.as_str()).collect();
                return Err(Error::system(format!(
                    "{}: {role}=\"{name}\": the system has no instance called '{name}' (instances: {})",
                    what(),
                    known.join(", ")
                )));
            }
        }
        Ok(Some(roles))
    }

    /// (role, instance) of every role given.
    pub fn named(&self) -> Vec<(&'static str, &str)> {
        let mut v = vec![("controller", self.controller.as_str())];
        for (role, name) in [
            ("valve", &self.valve),
            ("brake", &self.brake),
            ("cylinder", &self.cylinder),
            ("piezo", &self.piezo),
        ] {
            if let Some(n) = name {
                v.push((role, n.as_str()));
            }
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn system(annotation: &str) -> SystemDescription {
        let xml = pneutronic::system::POSITIONING_SSD;
        let start = xml
            .find("<ssc:Annotation type=\"org.pneutronic.paper\">")
            .unwrap();
        let end =
            start + xml[start..].find("</ssc:Annotation>").unwrap() + "</ssc:Annotation>".len();
        let edited = format!("{}{annotation}{}", &xml[..start], &xml[end..]);
        pneutronic::system::ssd::read_ssd(&edited, std::path::Path::new("."), "test").unwrap()
    }

    #[test]
    fn the_positioning_system_opts_in_with_all_five_roles() {
        let s = SystemDescription::positioning(std::path::Path::new(".")).unwrap();
        let r = Roles::of(&s).unwrap().expect("positioning.ssd opts in");
        assert_eq!(
            r.named(),
            [
                ("controller", "bec"),
                ("valve", "dpa"),
                ("brake", "dpf"),
                ("cylinder", "mpl"),
                ("piezo", "sep")
            ]
        );
    }

    #[test]
    fn without_the_annotation_a_system_does_not_opt_in() {
        assert_eq!(Roles::of(&system("")).unwrap(), None);
        let other =
            r#"<ssc:Annotation type="org.example"><Roles controller="bec"/></ssc:Annotation>"#;
        assert_eq!(Roles::of(&system(other)).unwrap(), None);
    }

    #[test]
    fn only_the_controller_is_required() {
        let a = r#"<ssc:Annotation type="org.pneutronic.paper"><Roles controller="bec"/></ssc:Annotation>"#;
        let r = Roles::of(&system(a)).unwrap().unwrap();
        assert_eq!(r.named(), [("controller", "bec")]);
    }

    #[test]
    fn a_wrong_annotation_is_an_error_naming_what_is_wrong() {
        let a = r#"<ssc:Annotation type="org.pneutronic.paper"><Roles controller="bec" piezo="stage"/></ssc:Annotation>"#;
        let e = Roles::of(&system(a)).unwrap_err().to_string();
        assert!(
            e.contains("piezo=\"stage\": the system has no instance called 'stage'")
                && e.contains("bec, dpa"),
            "{e}"
        );
        let a =
            r#"<ssc:Annotation type="org.pneutronic.paper"><Roles valve="dpa"/></ssc:Annotation>"#;
        let e = Roles::of(&system(a)).unwrap_err().to_string();
        assert!(
            e.contains("the org.pneutronic.paper annotation: expected <Roles"),
            "{e}"
        );
    }
}
