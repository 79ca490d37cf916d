//! Reading the one fact packaging needs from a modelDescription.xml: the
//! `modelIdentifier` of its `<CoSimulation>` element.
//!
//! A small scanner rather than an XML library: the XML was just written by
//! our own export layer, we need one attribute, and the scanner still skips
//! comments, processing instructions, CDATA and quoted `>` so that it cannot
//! be fooled by them.

use anyhow::{anyhow, bail, Result};

/// The `modelIdentifier` attribute of the first `<CoSimulation>` element.
///
/// Entities are not decoded: a modelIdentifier is a C identifier, so one
/// holding `&...;` is wrong anyway, and it will show in the comparison with
/// the library name.
pub fn co_simulation_model_identifier(xml: &str) -> Result<String> {
    let mut rest = xml;
    while let Some(start) = rest.find('<') {
        rest = &rest[start..];
        // Markup that is not an element, and may contain anything.
        let skip = [
            ("<!--", "-->"),
            ("<![CDATA[", "]]>"),
            ("<?", "?>"),
            ("<!", ">"),
        ]
        .into_iter()
        .find(|(open, _)| rest.starts_with(open));
        if let Some((open, close)) = skip {
            let end = rest[open.len()..]
                .find(close)
                .ok_or_else(|| anyhow!("unterminated `{open}` in the XML"))?;
            rest = &rest[open.len() + end + close.len()..];
            continue;
        }

        let tag_len = tag_length(rest).ok_or_else(|| anyhow!("unterminated tag in the XML"))?;
        let tag = &rest[1..tag_len - 1]; // between `<` and `>`
        rest = &rest[tag_len..];

        let name_len = tag
            .find(|c: char| c.is_whitespace() || c == '/')
            .unwrap_or(tag.len());
        if &tag[..name_len] != "CoSimulation" {
            continue;
        }
        return attributes(&tag[name_len..])?
            .into_iter()
            .find(|(name, _)| *name == "modelIdentifier")
            .map(|(_, value)| value.to_owned())
            .ok_or_else(|| anyhow!("<CoSimulation> has no modelIdentifier attribute"));
    }
    bail!("no <CoSimulation> element: is this a co-simulation FMU?")
}

/// Length of the tag at the start of `text` up to and including its `>`,
/// ignoring any `>` inside quoted attribute values.
fn tag_length(text: &str) -> Option<usize> {
    let mut quote = None;
    for (i, c) in text.char_indices() {
        match (quote, c) {
            (None, '"' | '\'') => quote = Some(c),
            (Some(q), _) if c == q => quote = None,
            (None, '>') => return Some(i + 1),
            _ => {}
        }
    }
    None
}

/// The `name="value"` pairs of a tag's inside (after its name), in order.
fn attributes(mut text: &str) -> Result<Vec<(&str, &str)>> {
    let mut found = Vec::new();
    loop {
        text = text.trim_start();
        if text.is_empty() || text == "/" {
            return Ok(found);
        }
        let (name, after_name) = text
            .split_once('=')
            .ok_or_else(|| anyhow!("malformed attribute near `{}`", snippet(text)))?;
        let name = name.trim_end();
        if name.is_empty() || name.contains(char::is_whitespace) {
            bail!("malformed attribute near `{}`", snippet(text));
        }
        let after_name = after_name.trim_start();
        let quote = after_name
            .chars()
            .next()
            .filter(|c| matches!(c, '"' | '\''))
            .ok_or_else(|| anyhow!("attribute `{name}` has no quoted value"))?;
        let value_and_rest = &after_name[1..];
        let end = value_and_rest
            .find(quote)
            .ok_or_else(|| anyhow!("attribute `{name}` has an unterminated value"))?;
        found.push((name, &value_and_rest[..end]));
        text = &value_and_rest[end + 1..];
    }
}

fn snippet(text: &str) -> &str {
    let end = text.char_indices().nth(30).map_or(text.len(), |(i, _)| i);
    &text[..end]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id(xml: &str) -> Result<String> {
        co_simulation_model_identifier(xml)
    }

    #[test]
    fn reads_a_typical_model_description() {
        let xml = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="lag" guid="{0a1b2c3d}"
    description="first-order lag: y' = (u - y) / T, T > 0">
  <CoSimulation
      modelIdentifier="lag"
      canHandleVariableCommunicationStepSize="true"
      canGetAndSetFMUstate="true"/>
  <ModelVariables/>
</fmiModelDescription>"#;
        assert_eq!(id(xml).unwrap(), "lag");
    }

    #[test]
    fn accepts_other_attribute_orders_quotes_spacing_and_children() {
        assert_eq!(
            id("<a><CoSimulation needsExecutionTool='false' modelIdentifier = 'valve' ></CoSimulation></a>")
                .unwrap(),
            "valve"
        );
        assert_eq!(
            id(r#"<CoSimulation modelIdentifier="piezo"><SourceFiles><File name="x.c"/></SourceFiles></CoSimulation>"#)
                .unwrap(),
            "piezo"
        );
    }

    #[test]
    fn is_not_fooled_by_look_alikes() {
        let xml = r#"<fmiModelDescription description="<CoSimulation modelIdentifier='quoted'/>">
  <!-- <CoSimulation modelIdentifier="commented"/> -->
  <![CDATA[<CoSimulation modelIdentifier="cdata"/>]]>
  <?pi <CoSimulation modelIdentifier="pi"/> ?>
  <ModelExchange modelIdentifier="me"/>
  <CoSimulationExtra modelIdentifier="longer-name"/>
  <CoSimulation modelIdentifierX="near-miss" modelIdentifier="real"/>
</fmiModelDescription>"#;
        assert_eq!(id(xml).unwrap(), "real");
    }

    #[test]
    fn missing_or_broken_input_is_an_error() {
        let message = |xml: &str| format!("{:#}", id(xml).unwrap_err());
        assert!(message("").contains("no <CoSimulation>"));
        assert!(message(
            "<fmiModelDescription><ModelExchange modelIdentifier='x'/></fmiModelDescription>"
        )
        .contains("no <CoSimulation>"));
        assert!(
            message("<CoSimulation canGetAndSetFMUstate='true'/>").contains("no modelIdentifier")
        );
        assert!(message("<CoSimulation modelIdentifier='x").contains("unterminated tag"));
        assert!(message("<CoSimulation modelIdentifier=x/>").contains("no quoted value"));
        assert!(message("<CoSimulation modelIdentifier/>").contains("malformed attribute"));
        assert!(
            message("<!-- never closed <CoSimulation modelIdentifier='x'/>")
                .contains("unterminated `<!--`")
        );
    }
}
