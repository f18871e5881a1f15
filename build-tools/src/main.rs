//! Builds the FMU libraries in release mode, checks them and packages them as .fmu archives.

mod docs;
mod fmu;
mod ssp;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::Command;

/// The FMUs of this workspace: (cargo package, modelIdentifier).
pub const FMUS: &[(&str, &str)] = &[
    ("fmu-plant", "SpherePlant"),
    ("fmu-controller", "SphereController"),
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
        Cmd::Package { out_dir } => {
            let root = workspace_root();
            let out_dir = if out_dir.is_absolute() {
                out_dir
            } else {
                root.join(out_dir)
            };
            let available: Vec<(&str, &str)> = FMUS
                .iter()
                .copied()
                .filter(|(_, id)| root.join(format!("modelDescription/{id}.xml")).exists())
                .collect();
            let mut build = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
            build.current_dir(&root).args(["build", "--release"]);
            for (package, _) in &available {
                build.args(["-p", package]);
            }
            println!(
                "building release libraries: {}",
                available.iter().map(|f| f.0).collect::<Vec<_>>().join(", ")
            );
            let status = build.status().context("running cargo build")?;
            anyhow::ensure!(status.success(), "cargo build --release failed");
            std::fs::create_dir_all(&out_dir)?;
            for &(package, id) in &available {
                let lib = root
                    .join("target/release")
                    .join(format!("lib{}.so", package.replace('-', "_")));
                let path = fmu::package(&root, id, &lib, &out_dir)?;
                println!("wrote {}", path.display());
            }
            if available.len() == FMUS.len() {
                let circle =
                    sphere_math::scenario::scenario("circle").expect("the circle scenario");
                let path = ssp::write_archive(&root, &out_dir, &circle)?;
                println!(
                    "wrote {} (both FMUs, connections, the circle scenario's start values)",
                    path.display()
                );
            }
            Ok(())
        }
    }
}
