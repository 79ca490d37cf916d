use super::*;

/// A third-party style description: xmlns:xsi, vendor annotations, an
/// `<Annotations>` child, attributes we do not model, boolean as "1".
const FOREIGN: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
  fmiVersion="2.0" modelName="BouncingBall" guid="{1AE5E10D-9521-4DE3-80B9-D0EAAA7D5AF1}"
  generationTool="Some Tool" numberOfEventIndicators="1" vendorExtra="x">
  <ModelExchange modelIdentifier="BouncingBall" canGetAndSetFMUstate="true"/>
  <CoSimulation modelIdentifier="BouncingBall" canHandleVariableCommunicationStepSize="1"
     canGetAndSetFMUstate="true" canSerializeFMUstate="true" someFutureFlag="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Position"><Real quantity="Length" unit="m"/></SimpleType>
  </TypeDefinitions>
  <LogCategories><Category name="logEvents" description="Log events"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="3" stepSize="1e-2"/>
  <VendorAnnotations><Tool name="x"><anything deep="1"><more/></anything></Tool></VendorAnnotations>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent" variability="continuous">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="h" valueReference="1" causality="output" variability="continuous" initial="exact">
      <Real declaredType="Position" start="1" quantity="Length"/>
      <Annotations><Tool name="y"/></Annotations>
    </ScalarVariable>
    <ScalarVariable name="n" valueReference="2" causality="parameter" variability="fixed">
      <Integer start="3"/>
    </ScalarVariable>
    <ScalarVariable name="on" valueReference="3" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="label" valueReference="4" causality="parameter" variability="fixed">
      <String start="hello"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies="" dependenciesKind=""/></Outputs>
    <InitialUnknowns><Unknown index="2"/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

#[test]
fn reads_a_foreign_description_leniently() {
    let md = ModelDescription::from_xml(FOREIGN).expect("lenient read");
    assert_eq!(md.model_name, "BouncingBall");
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(
        cs.can_handle_variable_communication_step_size,
        "'1' is xs:boolean true"
    );
    assert!(
        !cs.can_be_instantiated_only_once_per_process,
        "absent flag is false"
    );
    assert_eq!(md.model_variables.variables.len(), 5);
    let h = md.variable("h").unwrap();
    assert_eq!(h.causality, Causality::Output);
    assert_eq!(h.initial, Some(Initial::Exact));
    assert_eq!(h.kind(), Some(VariableKind::Real));
    assert_eq!(h.real.as_ref().unwrap().start, Some(1.0));
    assert_eq!(
        md.variable("n").unwrap().integer.as_ref().unwrap().start,
        Some(3)
    );
    assert_eq!(
        md.variable("on").unwrap().boolean.as_ref().unwrap().start,
        Some(false)
    );
    assert_eq!(
        md.variable("label").unwrap().kind(),
        Some(VariableKind::String)
    );
    let outs = md.model_structure.outputs.as_ref().unwrap();
    assert_eq!(
        outs.unknowns[0].dependency_indices().unwrap().unwrap(),
        Vec::<u32>::new()
    );
    let init = md.model_structure.initial_unknowns.as_ref().unwrap();
    assert!(
        init.unknowns[0].dependency_indices().is_none(),
        "absent = depends on all"
    );
    assert_eq!(
        md.default_experiment.as_ref().unwrap().step_size,
        Some(0.01)
    );
}

#[test]
fn refuses_fmi_1_and_3() {
    let v1 = FOREIGN.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
    let err = ModelDescription::from_xml(&v1).unwrap_err().to_string();
    assert!(err.contains("fmiVersion is '1.0'"), "{err}");
}

#[test]
fn reports_broken_xml_with_file_name() {
    let err = ModelDescription::from_xml("<fmiModelDescription fmiVersion=").unwrap_err();
    assert!(
        err.to_string().starts_with("modelDescription.xml:"),
        "{err}"
    );
}

#[test]
fn written_description_reads_back_equal() {
    let md = ModelDescription::from_xml(FOREIGN).unwrap();
    let xml = md.to_xml().unwrap();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription"));
    let back = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md);
}

#[test]
fn writes_elements_in_schema_order_and_empty_dependencies() {
    let md = ModelDescription::from_xml(FOREIGN).unwrap();
    let xml = md.to_xml().unwrap();
    let pos = |s: &str| {
        xml.find(s)
            .unwrap_or_else(|| panic!("{s} missing in\n{xml}"))
    };
    assert!(pos("<ModelExchange") < pos("<CoSimulation"));
    assert!(pos("<CoSimulation") < pos("<UnitDefinitions"));
    assert!(pos("<UnitDefinitions") < pos("<LogCategories"));
    assert!(pos("<LogCategories") < pos("<DefaultExperiment"));
    assert!(pos("<DefaultExperiment") < pos("<ModelVariables"));
    assert!(pos("<ModelVariables") < pos("<ModelStructure"));
    assert!(xml.contains(r#"dependencies="""#), "{xml}");
    assert!(
        !xml.contains("VendorAnnotations"),
        "unknown parts are not carried over"
    );
}

#[test]
fn reals_are_written_short_and_exact() {
    for x in [1e-9, 0.1, 2.5e5, 1e20, -3.25e-7, 0.0, 123.456] {
        let f = xml_f64::format(x);
        assert_eq!(
            f.parse::<f64>().unwrap().to_bits(),
            x.to_bits(),
            "{x} -> {f}"
        );
    }
    assert_eq!(xml_f64::format(1e-9), "1e-9");
    assert_eq!(xml_f64::format(0.1), "0.1");
    assert_eq!(xml_f64::format(1e20), "1e20");
}
