//! The master's loaders as untrusted-input parsers: the first byte picks what the rest is.
//! - 0: a modelDescription.xml;
//! - 1: an SSD (sources resolve inside a scratch folder and may not leave it);
//! - 2: an .ssp archive (unpacked into a scratch folder, then loaded);
//! - 3: a modelDescription.xml, a NUL, then an SSD whose every component gets that description:
//!   the loader and the resolution of connections, units and start values together;
//! - 0xF0 and above (before the four above, which take the rest by the byte modulo 4): an OSP
//!   `OspSystemStructure.xml` (its sources resolve inside the scratch folder).
//!
//! Whatever the input, the loaders return a value or an error message, never panic or hang.

use cosim::system::model_description::ModelDescription;
use cosim::system::{osp, resolve, ssp};

/// What the inputs reached, for the corpus replay test.
#[derive(Debug, Default, Clone, Copy)]
pub struct LoaderReach {
    pub descriptions: usize,
    pub systems: usize,
    pub archives: usize,
    pub resolved: usize,
    pub osp: usize,
    pub errors: usize,
}

fn text(bytes: &[u8]) -> Option<&str> {
    std::str::from_utf8(bytes).ok()
}

pub fn run_loaders(data: &[u8], reach: &mut LoaderReach) {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let scratch = tempfile::tempdir().expect("scratch folder");
    let ok = match mode % 4 {
        _ if mode >= 0xF0 => {
            text(rest).map(|t| osp::parse(t, scratch.path()).map(|_| reach.osp += 1))
        }
        0 => text(rest).map(|t| ModelDescription::parse(t).map(|_| reach.descriptions += 1)),
        1 => text(rest).map(|t| {
            ssp::parse(t, scratch.path(), Some(scratch.path())).map(|_| reach.systems += 1)
        }),
        2 => {
            let path = scratch.path().join("input.ssp");
            std::fs::write(&path, rest).expect("scratch file");
            Some(ssp::load(&path).map(|_| reach.archives += 1))
        }
        _ => {
            let split = rest.iter().position(|&b| b == 0).unwrap_or(rest.len());
            let (md, ssd) = (&rest[..split], rest.get(split + 1..).unwrap_or(&[]));
            match (text(md), text(ssd)) {
                (Some(md), Some(ssd)) => Some(ModelDescription::parse(md).and_then(|md| {
                    let system = ssp::parse(ssd, scratch.path(), Some(scratch.path()))?;
                    let mds = vec![&md; system.components.len()];
                    resolve::resolve(&system, &mds).map(|_| reach.resolved += 1)
                })),
                _ => None,
            }
        }
    };
    if let Some(Err(e)) = ok {
        // Every refusal says something.
        assert!(!format!("{e:#}").is_empty());
        reach.errors += 1;
    }
}
