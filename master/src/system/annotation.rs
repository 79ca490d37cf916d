//! The raw `<ssc:Annotation>`s of a system, for layers built on top of the
//! master: the master reads only its own type (`org.pneutronic.master`,
//! in [`super::ssd`]); any other type is kept as the XML text between its
//! tags, for whoever knows that type to read.

use quick_xml::events::Event;
use quick_xml::Reader;

/// One `<ssc:Annotation type="...">` of the top `<ssd:System>`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Annotation {
    /// Its `type` attribute, e.g. `org.pneutronic.paper`.
    pub type_name: String,
    /// The XML between `<ssc:Annotation ...>` and `</ssc:Annotation>`.
    pub content: String,
}

/// The annotations directly in `<Annotations>` of the top `<System>` of an
/// `.ssd` document (local names: any prefix), in document order.
pub fn system_annotations(xml: &str) -> Result<Vec<Annotation>, String> {
    let mut reader = Reader::from_str(xml);
    // Local names of the open elements.
    let mut path: Vec<String> = Vec::new();
    let mut out = Vec::new();
    loop {
        match reader.read_event().map_err(|e| e.to_string())? {
            Event::Start(e) => {
                let local = e.local_name().as_ref().to_string();
                let in_system_annotations = path.len() == 3
                    && path[1] == "System"
                    && path[2] == "Annotations"
                    && local == "Annotation";
                if in_system_annotations {
                    let type_name = match e.try_get_attribute("type").map_err(|e| e.to_string())? {
                        // A type is a dotted name: nothing to unescape.
                        Some(a) => a.value.into_owned(),
                        None => String::new(),
                    };
                    let end = e.to_end().into_owned();
                    let content = reader
                        .read_text(end.name())
                        .map_err(|e| e.to_string())?
                        .into_inner()
                        .into_owned();
                    out.push(Annotation { type_name, content });
                } else {
                    path.push(local);
                }
            }
            Event::End(_) => {
                path.pop();
            }
            Event::Eof => return Ok(out),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_the_top_systems_annotations_with_their_raw_content() {
        let xml = r#"<ssd:SystemStructureDescription xmlns:ssd="s" xmlns:ssc="c">
  <ssd:System name="s">
    <ssd:Elements><ssd:Component name="a" source="a.fmu"><ssc:Annotations>
      <ssc:Annotation type="x.component"><A/></ssc:Annotation>
    </ssc:Annotations></ssd:Component></ssd:Elements>
    <ssc:Annotations>
      <ssc:Annotation type="x.one"><One k="1"/></ssc:Annotation>
      <ssc:Annotation type="x.two">text &amp; <Two/></ssc:Annotation>
    </ssc:Annotations>
  </ssd:System>
  <ssd:DefaultExperiment><ssc:Annotations><ssc:Annotation type="x.experiment"/></ssc:Annotations></ssd:DefaultExperiment>
</ssd:SystemStructureDescription>"#;
        let a = system_annotations(xml).unwrap();
        let types: Vec<&str> = a.iter().map(|a| a.type_name.as_str()).collect();
        assert_eq!(types, ["x.one", "x.two"]);
        assert_eq!(a[0].content, r#"<One k="1"/>"#);
        assert_eq!(a[1].content, "text &amp; <Two/>");
    }

    #[test]
    fn broken_xml_is_an_error() {
        assert!(system_annotations("<a><System><Annotations><Annotation type='t'>").is_err());
    }
}
