//! The FMI 2.0 front end: its C types (`ffi`), the C ABI functions behind `export_fmi2!`
//! (`export`, with the checks and the panic containment the FMI 3.0 front end reuses), the
//! modelDescription.xml writer (`xml`) and a test kit that drives an exported model through its
//! C functions (`testkit`).

pub mod export;
pub mod ffi;
mod macros;
pub mod testkit;
pub mod xml;
