//! Every model crate ends with `fmu_export::export_fmu!`, which defines the
//! 34 `#[no_mangle]` fmi2 functions; rustc keeps exported symbols of every
//! upstream crate, so a binary linking valve, cylinder, piezo and
//! controller as rlibs defines each of them four times and the link fails
//! ("duplicate symbol: fmi2DoStep"). Nothing in this crate calls them (the
//! co-simulation loads the FMUs' own shared libraries, whose symbols the
//! executable neither exports nor interposes), so any one copy will do.
//! The clean fix belongs in the model crates (an `export` cargo feature
//! around `export_fmu!`, or the physics in crates of their own): see the
//! report of issue 8.
fn main() {
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-link-arg=-Wl,--allow-multiple-definition");
    }
}
