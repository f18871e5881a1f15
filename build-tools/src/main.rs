//! Builds the FMU libraries in release mode, checks them and packages them as .fmu archives.

mod docs;
mod fmu;
mod ssp;
mod standard;
mod toolchain;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use toolchain::Platform;

/// The FMUs of this workspace: (cargo package, modelIdentifier, the FMI versions it is for).
pub const FMUS: &[(&str, &str, &[standard::Standard])] = &[
    ("fmu-plant", "SpherePlant", standard::BOTH),
    ("fmu-controller", "SphereController", standard::BOTH),
    // Clocks exist in FMI 3.0 only.
    (
        "fmu-controller-clocked",
        "SphereControllerClocked",
        &[standard::Standard::Fmi3],
    ),
];

#[derive(Parser)]
#[command(about = "Build, check and package the sphere-fmu FMUs")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Build the release libraries and write target/fmu/<modelIdentifier>.fmu for each FMU.
    Package {
        /// Where the .fmu files go.
        #[arg(long, default_value = "target/fmu")]
        out_dir: PathBuf,
        /// The platforms to build and put into each FMU (win64 takes a few minutes more).
        #[arg(long, value_delimiter = ',', default_values = ["linux64", "win64"])]
        platforms: Vec<Platform>,
    },
    /// Build the cross-platform test program (platform-check) for linux64 and win64 into
    /// target/platform-check/<platform>/.
    TestProgram {
        #[arg(long, value_delimiter = ',', default_values = ["linux64", "win64"])]
        platforms: Vec<Platform>,
    },
}

fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("workspace")
        .to_path_buf()
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Cmd::Package { out_dir, platforms } => {
            let root = workspace_root();
            let out_dir = if out_dir.is_absolute() {
                out_dir
            } else {
                root.join(out_dir)
            };
            let available: Vec<(&str, &str, &[standard::Standard])> = FMUS
                .iter()
                .copied()
                .filter(|(_, id, standards)| {
                    standards
                        .iter()
                        .all(|s| s.model_description(&root, id).exists())
                })
                .collect();
            let packages: Vec<&str> = available.iter().map(|f| f.0).collect();
            let folders = Platform::build_all(&platforms, &root, &packages)?;
            // One binary per model and platform serves both versions; FMI 3.0 under fmi3/.
            for standard in [standard::Standard::Fmi2, standard::Standard::Fmi3] {
                let dir = match standard {
                    standard::Standard::Fmi2 => out_dir.clone(),
                    standard::Standard::Fmi3 => out_dir.join("fmi3"),
                };
                std::fs::create_dir_all(&dir)?;
                for &(package, id, standards) in &available {
                    if !standards.contains(&standard) {
                        continue;
                    }
                    let binaries: Vec<fmu::Binary> = folders
                        .iter()
                        .map(|(platform, folder)| fmu::Binary {
                            platform: *platform,
                            path: folder.join(platform.library(package)),
                        })
                        .collect();
                    let path = fmu::package(&root, (standard, standards), id, &binaries, &dir)?;
                    println!("wrote {}", path.display());
                }
                let in_loop = |id: &str| available.iter().any(|f| f.1 == id);
                if in_loop("SpherePlant") && in_loop("SphereController") {
                    let circle =
                        sphere_math::scenario::scenario("circle").expect("the circle scenario");
                    let path = ssp::write_archive(&root, standard, &dir, &circle)?;
                    println!(
                        "wrote {} ({} FMUs, connections, the circle scenario's start values)",
                        path.display(),
                        standard.label()
                    );
                }
            }
            Ok(())
        }
        Cmd::TestProgram { platforms } => {
            let root = workspace_root();
            for (platform, folder) in Platform::build_all(&platforms, &root, &["platform-check"])? {
                let exe = platform.executable("platform-check");
                let dest = root.join("target/platform-check").join(platform.folder());
                std::fs::create_dir_all(&dest)?;
                std::fs::copy(folder.join(&exe), dest.join(&exe))
                    .with_context(|| format!("copying {exe}"))?;
                println!("wrote {}", dest.join(&exe).display());
            }
            Ok(())
        }
    }
}
