//! Archives and system descriptions are untrusted input: a crafted `.fmu`,
//! `.ssp` or `.ssd` can neither make the master read or load anything
//! outside its own folder nor quote a foreign file in a message. Each
//! fixture is built here with the zip crate; none needs a packaged FMU.

use std::io::Write;
use std::path::{Path, PathBuf};

use pneutronic::system::ssd::{read_ssd, read_ssp};
use pneutronic::{Fmu, SystemDescription};
use zip::write::SimpleFileOptions;

/// A file that exists on every Linux machine, whose text must never show up
/// in a message.
const SECRET: &str = "/etc/passwd";

fn secret_text() -> String {
    std::fs::read_to_string(SECRET).unwrap_or_default()
}

enum Entry<'a> {
    File(&'a str, &'a [u8]),
    Link(&'a str, &'a str),
}

fn zip_file(dir: &Path, name: &str, entries: &[Entry]) -> PathBuf {
    let path = dir.join(name);
    let mut zip = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let options = SimpleFileOptions::default();
    for entry in entries {
        match entry {
            Entry::File(name, bytes) => {
                zip.start_file(*name, options).unwrap();
                zip.write_all(bytes).unwrap();
            }
            Entry::Link(name, target) => zip.add_symlink(*name, *target, options).unwrap(),
        }
    }
    zip.finish().unwrap();
    path
}

fn assert_no_foreign_text(message: &str) {
    let secret = secret_text();
    if let Some(first_line) = secret.lines().next() {
        assert!(
            !message.contains(first_line),
            "the message quotes {SECRET}: {message}"
        );
    }
}

#[test]
fn an_fmu_whose_description_is_a_link_to_a_system_file_is_refused_without_reading_it() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = zip_file(
        dir.path(),
        "evil.fmu",
        &[Entry::Link("modelDescription.xml", SECRET)],
    );
    let message = Fmu::open(&fmu).unwrap_err().to_string();
    assert!(message.contains("evil.fmu"), "{message}");
    assert!(
        message.contains("`modelDescription.xml` is a symbolic link"),
        "{message}"
    );
    assert_no_foreign_text(&message);
}

#[test]
fn an_fmu_whose_binary_is_a_link_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = zip_file(
        dir.path(),
        "evil.fmu",
        &[
            Entry::File("modelDescription.xml", b"<fmiModelDescription/>"),
            Entry::Link(
                "binaries/linux64/evil.so",
                "/usr/lib/x86_64-linux-gnu/libc.so.6",
            ),
        ],
    );
    let message = Fmu::open(&fmu).unwrap_err().to_string();
    assert!(
        message.contains("`binaries/linux64/evil.so` is a symbolic link"),
        "{message}"
    );
}

#[test]
fn an_fmu_entry_that_climbs_out_of_its_folder_is_refused_and_not_written() {
    let dir = tempfile::tempdir().unwrap();
    let fmu = zip_file(
        dir.path(),
        "evil.fmu",
        &[Entry::File(
            "../../../../../../tmp/pneutronic-escaped.txt",
            b"x",
        )],
    );
    let message = Fmu::open(&fmu).unwrap_err().to_string();
    assert!(message.contains("leaves the archive's folder"), "{message}");
    assert!(!Path::new("/tmp/pneutronic-escaped.txt").exists());
}

#[test]
fn an_ssp_whose_structure_is_a_link_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = zip_file(
        dir.path(),
        "evil.ssp",
        &[Entry::Link("SystemStructure.ssd", SECRET)],
    );
    let message = read_ssp(&ssp).unwrap_err().to_string();
    assert!(
        message.contains("`SystemStructure.ssd` is a symbolic link"),
        "{message}"
    );
    assert_no_foreign_text(&message);
}

fn ssd_with(component_source: &str, binding_source: Option<&str>) -> String {
    let binding = binding_source
        .map(|s| {
            format!(
                r#"<ssd:ParameterBindings><ssd:ParameterBinding source="{s}"/></ssd:ParameterBindings>"#
            )
        })
        .unwrap_or_default();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="evil">
  <ssd:System name="evil">
    <ssd:Elements>
      <ssd:Component name="a" type="application/x-fmu-sharedlibrary" source="{component_source}">
        {binding}
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>"#
    )
}

/// An `.ssp` holding only `SystemStructure.ssd` with the given text.
fn ssp_with(dir: &Path, ssd: &str) -> PathBuf {
    zip_file(
        dir,
        "evil.ssp",
        &[Entry::File("SystemStructure.ssd", ssd.as_bytes())],
    )
}

#[test]
fn a_parameter_file_outside_the_archive_is_refused_without_reading_it() {
    let dir = tempfile::tempdir().unwrap();
    for source in [SECRET, "../../../../../../../etc/passwd"] {
        let ssp = ssp_with(dir.path(), &ssd_with("resources/a.fmu", Some(source)));
        let message = read_ssp(&ssp).unwrap_err().to_string();
        assert!(message.contains("leaves the system's folder"), "{message}");
        assert_no_foreign_text(&message);
    }
}

#[test]
fn a_component_fmu_outside_the_archive_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let system = read_ssp(&ssp_with(dir.path(), &ssd_with("../../outside.fmu", None))).unwrap();
    let message = system
        .resolve_source(&system.components[0], None)
        .unwrap_err()
        .to_string();
    assert!(message.contains("FMU of instance a"), "{message}");
    assert!(message.contains("leaves the system's folder"), "{message}");
}

#[test]
fn a_local_description_may_name_fmus_anywhere_on_the_users_disk() {
    // The user's own .ssd with its FMUs in another folder, by absolute path:
    // resolved as written (it is an error only because no FMU is there).
    let dir = tempfile::tempdir().unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    let fmu = elsewhere.path().join("a.fmu");
    std::fs::write(&fmu, b"not really an fmu").unwrap();
    let system: SystemDescription = read_ssd(
        &ssd_with(fmu.to_str().unwrap(), None),
        dir.path(),
        "mine.ssd",
    )
    .unwrap();
    assert_eq!(
        system.resolve_source(&system.components[0], None).unwrap(),
        fmu
    );
}
