//! Compiles the variadic fmi2CallbackLogger shim (stable Rust cannot define a C-variadic function).
fn main() {
    println!("cargo:rerun-if-changed=src/import/logger.c");
    cc::Build::new().file("src/import/logger.c").warnings(true).compile("railrig_fmi2_logger");
}
