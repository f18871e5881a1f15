//! The FMI 2.0 logger callback is variadic: a few lines of C (src/fmi2/logger.c) format it.
fn main() {
    println!("cargo:rerun-if-changed=src/fmi2/logger.c");
    cc::Build::new()
        .file("src/fmi2/logger.c")
        .warnings(true)
        .compile("cosim_fmi2_logger");
}
