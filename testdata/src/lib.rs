//! The third-party test FMUs: where the tests find them, and where they come from.
//!
//! A file such as `reference-fmus/Feedthrough.fmu` is looked up, in this order, in the folder named
//! by `SPHERE_FMU_TESTDATA`, in `../shared/thirdparty` beside the repository, and in the cache
//! `target/testdata`, which `cargo run -p testdata -- fetch` fills from the upstream sources in
//! [`DATASETS`] (pinned, verified by SHA-256 or commit hash). The Rust tests call [`require`]; the
//! Python tests ask the `testdata locate` command, so both follow one set of rules.

pub mod fetch;

use std::io::Write;
use std::path::{Path, PathBuf};

/// The environment variable naming a folder laid out like `../shared/thirdparty`.
pub const ENV_VAR: &str = "SPHERE_FMU_TESTDATA";
/// The one command that fetches every dataset into the cache.
pub const FETCH_COMMAND: &str = "cargo run -p testdata -- fetch";

/// Where a dataset comes from upstream.
#[derive(Debug, Clone, Copy)]
pub enum Source {
    /// A release archive (zip), verified by its SHA-256; `select` maps entry-path prefixes in the
    /// archive to files of the dataset (`("2.0/", ".fmu")`: every `2.0/*.fmu`).
    Archive {
        url: &'static str,
        sha256: &'static str,
        select: (&'static str, &'static str),
    },
    /// Files of a git repository at a commit, verified by the commit hash and each file's SHA-256.
    Git {
        url: &'static str,
        commit: &'static str,
        /// (path in the repository, SHA-256 or "" for a licence text kept as it is).
        files: &'static [(&'static str, &'static str)],
    },
}

/// A folder of test data, named as under `../shared/thirdparty`.
#[derive(Debug, Clone, Copy)]
pub struct Dataset {
    pub name: &'static str,
    pub what: &'static str,
    pub licence: &'static str,
    pub source: Source,
}

const REFERENCE_FMUS_ZIP: &str = "https://github.com/modelica/Reference-FMUs/releases/download/v0.0.41/Reference-FMUs-0.0.41.zip";
const REFERENCE_FMUS_SHA256: &str =
    "62babca76b9c23a51c3096be4bb5930ff8b4388659056be3c0c4ef7a3aeb5403";

pub const DATASETS: &[Dataset] = &[
    Dataset {
        name: "reference-fmus",
        what: "Modelica Reference FMUs v0.0.41, FMI 2.0 (BouncingBall, Dahlquist, Feedthrough, Resource, Stair, VanDerPol, ...)",
        licence: "BSD-2-Clause",
        source: Source::Archive {
            url: REFERENCE_FMUS_ZIP,
            sha256: REFERENCE_FMUS_SHA256,
            select: ("2.0/", ".fmu"),
        },
    },
    Dataset {
        name: "reference-fmus-3",
        what: "Modelica Reference FMUs v0.0.41, FMI 3.0",
        licence: "BSD-2-Clause",
        source: Source::Archive {
            url: REFERENCE_FMUS_ZIP,
            sha256: REFERENCE_FMUS_SHA256,
            select: ("3.0/", ".fmu"),
        },
    },
    Dataset {
        name: "osp-quarter-truck",
        what: "Open Simulation Platform quarter truck (Chassis, Wheel) with its OSP configuration",
        licence: "MIT",
        source: Source::Git {
            url: "https://github.com/open-simulation-platform/libcosimpy",
            commit: "15e50efe84cd02524c1a4477207ca55353dc2ab3",
            files: &[
                (
                    "tests/data/fmi2/quarter_truck/Chassis.fmu",
                    "1305cb9e43d41dd00b0e3b24e2e9be684120d675539d6e93faf7dd42e2f13401",
                ),
                (
                    "tests/data/fmi2/quarter_truck/Wheel.fmu",
                    "8db731ede98a67901e6a633c2837cc0de4ff5c8bb292a270df1978af3c6ad5cc",
                ),
                (
                    "tests/data/fmi2/quarter_truck/OspSystemStructure.xml",
                    "679c62fee96119420463f4bc55d848d7be6d849de7c29657dc32dee971051746",
                ),
                ("LICENSE", ""),
            ],
        },
    },
];

/// The repository's root (this crate's parent folder).
pub fn repository() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("testdata lives in the repository")
        .to_path_buf()
}

/// The cache the fetch fills.
pub fn cache() -> PathBuf {
    repository().join("target").join("testdata")
}

/// The places looked in, in order, each with how it is named in messages.
pub fn roots() -> Vec<(PathBuf, String)> {
    let mut roots = Vec::new();
    if let Some(dir) = std::env::var_os(ENV_VAR).filter(|d| !d.is_empty()) {
        roots.push((PathBuf::from(dir), format!("${ENV_VAR}")));
    }
    roots.push((
        repository().join("..").join("shared").join("thirdparty"),
        "../shared/thirdparty".to_string(),
    ));
    roots.push((cache(), "the cache target/testdata".to_string()));
    roots
}

pub fn dataset(name: &str) -> Option<&'static Dataset> {
    DATASETS.iter().find(|d| d.name == name)
}

/// `reference-fmus/Feedthrough.fmu` found in the first root that has it, or why not.
pub fn locate(path: &str) -> Result<PathBuf, String> {
    let set = path.split('/').next().unwrap_or("");
    if dataset(set).is_none() {
        return Err(format!(
            "{path}: `{set}` is no known test dataset (known: {})",
            DATASETS
                .iter()
                .map(|d| d.name)
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let cache = cache();
    let mut looked = Vec::new();
    for (root, label) in roots() {
        // A cache folder counts only when a completed, verified fetch of today's pin made it.
        if root == cache && !fetch::is_complete(&root, set) {
            looked.push(label);
            continue;
        }
        let file = root.join(path);
        if file.exists() {
            return Ok(file.canonicalize().unwrap_or(file));
        }
        looked.push(label);
    }
    Err(format!(
        "test data {path} not found (looked in {}); fetch it with `{FETCH_COMMAND}`",
        looked.join(", ")
    ))
}

/// Missing test data fails the run under CI (`CI=true`) and is a skip elsewhere.
pub fn required_strictly() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
}

/// The file, or `None` after reporting the calling test as skipped (by its name, the reason and
/// the fetch command); under `CI=true` missing data panics instead. Written straight to stderr so
/// that cargo's output capture does not hide it.
pub fn require(path: &str) -> Option<PathBuf> {
    match locate(path) {
        Ok(p) => Some(p),
        Err(why) if required_strictly() => panic!("{why} (CI=true: test data is required)"),
        Err(why) => {
            let thread = std::thread::current();
            let test = thread.name().unwrap_or("a test");
            let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
            None
        }
    }
}

/// `let fmu = testdata::require_or_skip!("reference-fmus/Dahlquist.fmu");` in a test returns from
/// it (a skip, reported) when the file is not available.
#[macro_export]
macro_rules! require_or_skip {
    ($path:expr) => {
        match $crate::require($path) {
            Some(p) => p,
            None => return,
        }
    };
}

/// Lower-case hex of a byte string.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of a file, in hex.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    use sha2::Digest;
    use std::io::Read;
    let mut hasher = sha2::Sha256::new();
    let mut file = std::fs::File::open(path)?;
    let mut buffer = vec![0u8; 1 << 16];
    loop {
        let n = file.read(&mut buffer)?;
        if n == 0 {
            return Ok(hex(&hasher.finalize()));
        }
        hasher.update(&buffer[..n]);
    }
}
