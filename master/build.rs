//! Compiles the C shim of the FMU logger callback (see src/import/logger.c).

fn main() {
    println!("cargo:rerun-if-changed=src/import/logger.c");
    cc::Build::new()
        .file("src/import/logger.c")
        .warnings(true)
        .compile("pneutronic_logger");
}
