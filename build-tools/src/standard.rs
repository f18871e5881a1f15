//! The FMI versions an FMU of ours is packaged for, and what differs between them in an archive.

use crate::toolchain::Platform;
use std::path::{Path, PathBuf};

/// The FMI version an archive is packaged for; both come from one binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Standard {
    Fmi2,
    Fmi3,
}

/// The FMUs built for both versions from one binary.
pub const BOTH: &[Standard] = &[Standard::Fmi2, Standard::Fmi3];

impl Standard {
    /// The C functions of this version.
    pub fn functions(self) -> &'static [&'static str] {
        match self {
            Standard::Fmi2 => &fmi_export::fmi2::ffi::FMI2_FUNCTIONS,
            Standard::Fmi3 => &fmi_export::fmi3::ffi::FMI3_FUNCTIONS,
        }
    }

    /// The committed (generated, test-checked) model description.
    pub fn model_description(self, root: &Path, id: &str) -> PathBuf {
        match self {
            Standard::Fmi2 => root.join(format!("modelDescription/{id}.xml")),
            Standard::Fmi3 => root.join(format!("modelDescription/fmi3/{id}.xml")),
        }
    }

    /// The attribute the binary checks at instantiation.
    pub fn token_attribute(self) -> &'static str {
        match self {
            Standard::Fmi2 => "guid",
            Standard::Fmi3 => "instantiationToken",
        }
    }

    /// The platform folder under binaries/ (FMI 3.0 names them by architecture and system).
    pub fn binary_folder(self, platform: Platform) -> &'static str {
        match (self, platform) {
            (Standard::Fmi2, Platform::Linux64) => "linux64",
            (Standard::Fmi2, Platform::Win64) => "win64",
            (Standard::Fmi3, Platform::Linux64) => "x86_64-linux",
            (Standard::Fmi3, Platform::Win64) => "x86_64-windows",
        }
    }

    pub fn label(self) -> &'static str {
        match self {
            Standard::Fmi2 => "FMI 2.0",
            Standard::Fmi3 => "FMI 3.0",
        }
    }
}
