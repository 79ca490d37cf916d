//! The generated modelDescription.xml: written once with an empty GUID,
//! hashed, and the GUID put into it, which must be the very text the
//! serializer writes for the signed description.

use fmu_export::fmi2::model_description::ModelDescription;
use lag::Lag;

#[test]
fn the_signed_description_is_what_the_serializer_writes_for_it() {
    let d = fmu_export::describe::<Lag>().unwrap();
    assert_eq!(d.xml, d.description.to_xml().unwrap());
    assert!(
        d.xml.contains(&format!(" guid=\"{}\"", d.guid)),
        "{}",
        d.xml
    );
    // It reads back to the same description, GUID and all.
    let back = ModelDescription::from_xml(&d.xml).unwrap();
    assert_eq!(back.guid, d.guid);
}
