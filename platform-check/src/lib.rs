//! The importer behind the `platform-check` program and the binary benchmarks: the FMU binaries of
//! this platform driven through their C ABI.

pub mod circle;
pub mod library;
pub mod table;
