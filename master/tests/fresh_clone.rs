//! On a fresh clone (no FMUs packaged) the FMU tests skip with one line
//! saying what to run, unless PNEUTRONIC_REQUIRE_FMUS=1 makes them fail.
//! One test in its own binary: it changes the environment.

mod common;

use common::*;

#[test]
fn missing_fmus_skip_or_fail_as_asked() {
    let empty = tempfile::tempdir().unwrap();
    std::env::set_var("PNEUTRONIC_FMU_DIRS", empty.path());
    std::env::remove_var(REQUIRE_FMUS);
    assert!(!packaged(&["lag"]));
    std::env::set_var(REQUIRE_FMUS, "1");
    let failure = std::panic::catch_unwind(|| packaged(&["lag", "gain"])).unwrap_err();
    let message = failure.downcast_ref::<String>().unwrap();
    assert_eq!(
        message,
        "skipped: FMUs not packaged; run `cargo xtask test` (missing: lag, gain)"
    );
}
