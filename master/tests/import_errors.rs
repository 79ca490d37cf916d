//! Every way an FMU file can be unusable, each with a message that names
//! the file and what is wrong.

mod common;

use std::sync::Arc;

use common::*;
use pneutronic::import::{Instance, InstanceOptions};
use pneutronic::{Error, Fmu};

fn open_err(path: &std::path::Path) -> String {
    let e = Fmu::open(path).expect_err("the FMU must be refused");
    assert!(matches!(e, Error::Fmu { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains(&path.display().to_string()),
        "the message names the file: {msg}"
    );
    msg
}

#[test]
fn lag_imports_with_its_34_functions_and_dependencies() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let fmu = Fmu::open(&fmu("lag")).unwrap();
    assert_eq!(fmu.model_identifier(), "lag");
    let (y, _) = fmu.variable("y").unwrap();
    assert_eq!(
        fmu.direct_dependencies(y),
        Some(&[][..]),
        "lag.y has no direct feedthrough"
    );
    let (u, _) = fmu.variable("u").unwrap();
    assert!(!fmu.input_feeds_through(u));
    let dir = fmu.extracted_dir().to_path_buf();
    assert!(dir.join("binaries/linux64/lag.so").is_file());
    drop(fmu);
    assert!(!dir.exists(), "the private folder is removed with the Fmu");
}

#[test]
fn a_missing_file_is_named() {
    let msg = open_err(std::path::Path::new("/nonexistent/nothing.fmu"));
    assert!(msg.contains("cannot open the FMU"), "{msg}");
}

#[test]
fn a_corrupt_zip_is_refused() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = write(dir.path(), "corrupt.fmu", "this is not a zip archive");
    let msg = open_err(&path);
    assert!(msg.contains("not a valid FMU"), "{msg}");
    // A truncated real FMU too.
    let bytes = std::fs::read(fmu("lag")).unwrap();
    let cut = dir.path().join("truncated.fmu");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    assert!(open_err(&cut).contains("not a valid FMU"));
}

#[test]
fn a_missing_or_unreadable_model_description_is_named() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let none = broken_fmu(dir.path(), "lag", "no-md", |e| {
        e.retain(|(n, _)| n != "modelDescription.xml")
    });
    assert!(open_err(&none).contains("no readable modelDescription.xml"));
    let bad = broken_fmu(dir.path(), "lag", "bad-md", |e| {
        e.iter_mut()
            .find(|(n, _)| n == "modelDescription.xml")
            .unwrap()
            .1 = b"<fmiModelDescription fmiVersion=\"2.0\"".to_vec()
    });
    assert!(open_err(&bad).contains("unreadable modelDescription.xml"));
    let fmi1 = broken_fmu(dir.path(), "lag", "fmi1", |e| {
        edit_description(e, r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#)
    });
    let msg = open_err(&fmi1);
    assert!(msg.contains("only FMI 2.0"), "{msg}");
}

#[test]
fn a_missing_binary_is_named_with_the_platforms_present() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = broken_fmu(dir.path(), "lag", "no-binary", |e| {
        e.retain(|(n, _)| !n.starts_with("binaries/"))
    });
    let msg = open_err(&path);
    assert!(
        msg.contains("no binary for this platform: binaries/linux64/lag.so"),
        "{msg}"
    );
    assert!(msg.contains("platforms present: none"), "{msg}");
}

#[test]
fn a_model_exchange_only_fmu_is_refused() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = broken_fmu(dir.path(), "lag", "me", |e| {
        let md = description(e);
        let start = md.find("<CoSimulation").unwrap();
        let end = start + md[start..].find("/>").unwrap() + 2;
        // The lag offers both interfaces: without <CoSimulation> it is
        // a model-exchange FMU only.
        assert!(md.contains("<ModelExchange"), "{md}");
        let me = md[..start].to_string() + &md[end..];
        e.iter_mut()
            .find(|(n, _)| n == "modelDescription.xml")
            .unwrap()
            .1 = me.into_bytes();
    });
    let msg = open_err(&path);
    assert!(msg.contains("Model Exchange FMU only"), "{msg}");
}

#[test]
fn a_missing_symbol_is_named_with_the_binary() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    // A shared library that exports only one of the 34 functions.
    let dir = tempfile::tempdir().unwrap();
    let c = write(
        dir.path(),
        "partial.c",
        "const char* fmi2GetTypesPlatform(void) { return \"default\"; }\n",
    );
    let so = dir.path().join("partial.so");
    let status = std::process::Command::new("cc")
        .args(["-shared", "-fPIC", "-o"])
        .arg(&so)
        .arg(&c)
        .status()
        .expect("cc");
    assert!(status.success());
    let bytes = std::fs::read(&so).unwrap();
    let path = broken_fmu(dir.path(), "lag", "partial", |e| {
        e.iter_mut()
            .find(|(n, _)| n == "binaries/linux64/lag.so")
            .unwrap()
            .1 = bytes;
    });
    let msg = open_err(&path);
    assert!(
        msg.contains("binaries/linux64/lag.so does not export fmi2GetVersion"),
        "{msg}"
    );
}

#[test]
fn a_wrong_guid_is_refused_by_the_fmu_with_its_log_line() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = broken_fmu(dir.path(), "lag", "guid", |e| {
        let md = description(e);
        let start = md.find("guid=\"").unwrap() + 6;
        let end = start + md[start..].find('"').unwrap();
        let changed =
            md[..start].to_string() + "{00000000-0000-0000-0000-000000000000}" + &md[end..];
        e.iter_mut()
            .find(|(n, _)| n == "modelDescription.xml")
            .unwrap()
            .1 = changed.into_bytes();
    });
    let fmu = Arc::new(Fmu::open(&path).unwrap());
    let e = Instance::new(fmu, "lag1", &InstanceOptions::default()).expect_err("wrong GUID");
    let msg = e.to_string();
    assert!(
        msg.contains("instance lag1: fmi2Instantiate returned NULL"),
        "{msg}"
    );
    assert!(
        msg.contains("{00000000-0000-0000-0000-000000000000}"),
        "{msg}"
    );
    // The FMU's own line says why (it names the GUID).
    let Error::Call { log, .. } = e else { panic!() };
    assert!(
        log.iter()
            .any(|l| l.message.to_lowercase().contains("guid")),
        "{log:?}"
    );
}

#[test]
fn a_second_instance_is_refused_when_only_one_per_process_is_allowed() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = broken_fmu(dir.path(), "lag", "once", |e| {
        // In <ModelExchange> and in <CoSimulation>, which the master reads.
        for _ in 0..2 {
            edit_description(
                e,
                r#"canBeInstantiatedOnlyOncePerProcess="false""#,
                r#"canBeInstantiatedOnlyOncePerProcess="true""#,
            )
        }
    });
    let fmu = Arc::new(Fmu::open(&path).unwrap());
    let first = Instance::new(fmu.clone(), "a", &InstanceOptions::default()).unwrap();
    let e =
        Instance::new(fmu.clone(), "b", &InstanceOptions::default()).expect_err("second instance");
    let msg = e.to_string();
    assert!(
        msg.contains("cannot create instance b")
            && msg.contains("canBeInstantiatedOnlyOncePerProcess"),
        "{msg}"
    );
    drop(first);
    // Once the first is freed, a new one is allowed.
    Instance::new(fmu, "c", &InstanceOptions::default()).unwrap();
}

#[test]
fn many_instances_share_one_loaded_library() {
    if !packaged(&["lag", "gain"]) {
        return;
    }
    let fmu = Arc::new(Fmu::open(&fmu("lag")).unwrap());
    let instances: Vec<_> = (0..3)
        .map(|i| {
            Instance::new(fmu.clone(), &format!("lag{i}"), &InstanceOptions::default()).unwrap()
        })
        .collect();
    assert_eq!(Arc::strong_count(&fmu), 4);
    for i in &instances {
        assert!(Arc::ptr_eq(i.fmu(), &fmu));
    }
}
