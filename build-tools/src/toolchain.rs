//! The two toolchains the binaries are built with, installed when missing (and said so).
//!
//! - linux64: rustup's stable toolchain (the one running this program, `$CARGO`) through
//!   `cargo-zigbuild`, with zig as the linker against glibc 2.17's symbol versions.
//! - win64: Debian's `rustc-web`/`cargo-web` (1.96) building std from `rust-web-src` for
//!   `x86_64-win7-windows-gnu`, linked by Debian's mingw-w64 gcc. rustup cannot download a Windows
//!   std here, and rustup's compiler cannot build Debian's std sources, so this build always runs
//!   Debian's `cargo` and `rustc` by absolute path, never the first one on PATH.

use anyhow::{Context, Result, ensure};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicBool, Ordering};

pub const ZIGBUILD_VERSION: &str = "0.25.0";
pub const ZIGLANG_VERSION: &str = "0.17.1";
pub const LINUX_TARGET: &str = "x86_64-unknown-linux-gnu";
/// The oldest glibc Rust's std supports; the packager refuses a binary that needs a newer one.
pub const GLIBC_FLOOR: &str = "2.17";
/// Windows 7 and later, and wine 8.0: std then draws random numbers with `RtlGenRandom` instead
/// of `ProcessPrng`, which Windows before 10 and wine 8.0 lack.
pub const WINDOWS_TARGET: &str = "x86_64-win7-windows-gnu";
pub const DEBIAN_CARGO: &str = "/usr/bin/cargo";
pub const DEBIAN_RUSTC: &str = "/usr/bin/rustc";
/// Where `rust-web-src` puts std's sources for `-Zbuild-std`.
pub const DEBIAN_STD_SOURCES: &str = "/usr/lib/rustlib/src/rust/library";
pub const MINGW_GCC: &str = "x86_64-w64-mingw32-gcc";
pub const MINGW_OBJDUMP: &str = "x86_64-w64-mingw32-objdump";
/// `package<TAB>why` lines; test.sh installs the same list ahead, in the background.
const DEBIAN_WINDOWS_PACKAGES: &str = include_str!("../debian-windows-packages.txt");

fn debian_windows_packages() -> Vec<(&'static str, &'static str)> {
    DEBIAN_WINDOWS_PACKAGES
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .map(|l| l.split_once('\t').unwrap_or((l, "")))
        .collect()
}

/// A platform the FMUs carry a binary for, named as FMI 2.0 names its `binaries/` folders.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Platform {
    Linux64,
    Win64,
}

impl Platform {
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
        }
    }

    /// Build `packages` in release mode; the folder the artifacts are in.
    pub fn build(self, root: &Path, packages: &[&str]) -> Result<PathBuf> {
        match self {
            Platform::Linux64 => build_linux(root, packages),
            Platform::Win64 => build_windows(root, packages),
        }
    }

    /// `packages` built for every platform of `platforms` at once (their builds are independent
    /// and each leaves a core idle for long stretches: the link-time optimization of one crate at a
    /// time); the release folders in `platforms`' order.
    pub fn build_all(
        platforms: &[Platform],
        root: &Path,
        packages: &[&str],
    ) -> Result<Vec<(Platform, PathBuf)>> {
        std::thread::scope(|scope| {
            let builds: Vec<_> = platforms
                .iter()
                .map(|&p| (p, scope.spawn(move || p.build(root, packages))))
                .collect();
            builds
                .into_iter()
                .map(|(p, build)| {
                    let folder = build.join().unwrap_or_else(|_| {
                        Err(anyhow::anyhow!("the {} build panicked", p.folder()))
                    })?;
                    Ok((p, folder))
                })
                .collect()
        })
    }

    /// The file name of a cdylib crate's library.
    pub fn library(self, package: &str) -> String {
        let stem = package.replace('-', "_");
        match self {
            Platform::Linux64 => format!("lib{stem}.so"),
            Platform::Win64 => format!("{stem}.dll"),
        }
    }

    pub fn executable(self, package: &str) -> String {
        match self {
            Platform::Linux64 => package.to_string(),
            Platform::Win64 => format!("{package}.exe"),
        }
    }
}

static APT_UPDATED: AtomicBool = AtomicBool::new(false);

fn sudo() -> Option<&'static str> {
    let root = Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false);
    (!root).then_some("sudo")
}

fn status(cmd: &mut Command, what: &str) -> Result<()> {
    let status = cmd.status().with_context(|| format!("starting {what}"))?;
    ensure!(status.success(), "{what} failed ({status})");
    Ok(())
}

/// Install Debian packages that are not installed yet, saying which and why.
pub fn apt(packages: &[(&str, &str)]) -> Result<()> {
    let missing: Vec<_> = packages
        .iter()
        // "install ok installed": a package removed but not purged still answers `dpkg -s`.
        .filter(|(p, _)| {
            !Command::new("dpkg-query")
                .args(["-W", "-f=${Status}", p])
                .output()
                .is_ok_and(|o| o.status.success() && o.stdout == b"install ok installed")
        })
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    for (p, why) in &missing {
        println!("installing {p} (apt-get): {why}");
    }
    let run = |args: &[&str]| {
        let mut cmd = match sudo() {
            Some(s) => {
                let mut c = Command::new(s);
                c.arg("apt-get");
                c
            }
            None => Command::new("apt-get"),
        };
        cmd.args(args).env("DEBIAN_FRONTEND", "noninteractive");
        status(&mut cmd, "apt-get")
    };
    if !APT_UPDATED.swap(true, Ordering::SeqCst) {
        run(&["update", "-qq"])?;
    }
    // Another apt-get (test.sh's background preparation) may hold the lock: wait for it.
    let mut args = vec!["install", "-y", "-qq", "-o", "DPkg::Lock::Timeout=600"];
    args.extend(missing.iter().map(|(p, _)| *p));
    run(&args)
}

/// rustup's cargo: the one that runs this program.
pub fn rustup_cargo() -> PathBuf {
    std::env::var_os("CARGO").map_or_else(|| "cargo".into(), PathBuf::from)
}

/// `cargo-zigbuild` in target/tools, and the zig compiler from PyPI's `ziglang` in a venv there.
pub struct Zig {
    pub zigbuild: PathBuf,
    pub zig: PathBuf,
}

pub fn zig(root: &Path) -> Result<Zig> {
    let tools = root.join("target/tools");
    let zigbuild = tools.join("bin/cargo-zigbuild");
    let installed = Command::new(&zigbuild)
        .arg("--version")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains(ZIGBUILD_VERSION));
    if !installed {
        println!("installing cargo-zigbuild {ZIGBUILD_VERSION} into target/tools (cargo install)");
        status(
            Command::new(rustup_cargo())
                .args(["install", "-q", "--locked", "cargo-zigbuild"])
                .args(["--version", ZIGBUILD_VERSION, "--root"])
                .arg(&tools),
            "cargo install cargo-zigbuild",
        )?;
    }
    let venv = tools.join("zig-venv");
    let python = venv.join("bin/python");
    let zig_path = || -> Option<PathBuf> {
        let out = Command::new(&python)
            .args([
                "-c",
                "import ziglang, os; print(os.path.dirname(ziglang.__file__))",
            ])
            .output()
            .ok()?;
        out.status
            .success()
            .then(|| PathBuf::from(String::from_utf8_lossy(&out.stdout).trim()).join("zig"))
    };
    let zig = match zig_path().filter(|z| version_of(z).as_deref() == Some(ZIGLANG_VERSION)) {
        Some(z) => z,
        None => {
            println!(
                "installing zig {ZIGLANG_VERSION} (PyPI ziglang) into target/tools/zig-venv: the linker of the glibc 2.17 build"
            );
            let made = python.exists()
                || Command::new("python3")
                    .args(["-m", "venv"])
                    .arg(&venv)
                    .status()
                    .is_ok_and(|s| s.success());
            if !made {
                apt(&[("python3-venv", "Python's venv module")])?;
                status(
                    Command::new("python3").args(["-m", "venv"]).arg(&venv),
                    "python3 -m venv",
                )?;
            }
            status(
                Command::new(venv.join("bin/pip"))
                    .args(["install", "-q"])
                    .arg(format!("ziglang=={ZIGLANG_VERSION}")),
                "pip install ziglang",
            )?;
            zig_path().context("ziglang installed but not importable")?
        }
    };
    Ok(Zig { zigbuild, zig })
}

fn version_of(program: &Path) -> Option<String> {
    let out = Command::new(program).arg("version").output().ok()?;
    Some(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// Debian's compiler, std sources and mingw: installed, and the compiler and the std sources the
/// `-Zbuild-std` build needs are where the build looks for them.
pub fn windows() -> Result<()> {
    apt(&debian_windows_packages())?;
    let version = Command::new(DEBIAN_RUSTC)
        .arg("--version")
        .output()
        .context("running Debian's rustc")?;
    let version = String::from_utf8_lossy(&version.stdout).into_owned();
    ensure!(
        version.starts_with("rustc 1."),
        "{DEBIAN_RUSTC} does not answer like rustc: {version}"
    );
    let std_sources = Path::new(DEBIAN_STD_SOURCES);
    ensure!(
        std_sources.join("std/Cargo.toml").exists(),
        "{} lacks std's sources (package rust-web-src)",
        std_sources.display()
    );
    Ok(())
}

/// Build `packages` for linux64 (glibc 2.17) into target/linux64; returns the release folder.
pub fn build_linux(root: &Path, packages: &[&str]) -> Result<PathBuf> {
    let zig = zig(root)?;
    let mut cmd = Command::new(&zig.zigbuild);
    cmd.current_dir(root)
        .args(["zigbuild", "--release", "-q", "--target"])
        .arg(format!("{LINUX_TARGET}.{GLIBC_FLOOR}"))
        .args(["--target-dir", "target/linux64"])
        .env("CARGO", rustup_cargo())
        .env("CARGO_ZIGBUILD_ZIG_PATH", &zig.zig);
    for p in packages {
        cmd.args(["-p", p]);
    }
    println!(
        "building {} for linux64 (glibc >= {GLIBC_FLOOR}, cargo-zigbuild)",
        packages.join(", ")
    );
    status(&mut cmd, "cargo zigbuild")?;
    Ok(root
        .join("target/linux64")
        .join(LINUX_TARGET)
        .join("release"))
}

/// Build `packages` for win64 into target/win64; returns the release folder.
pub fn build_windows(root: &Path, packages: &[&str]) -> Result<PathBuf> {
    windows()?;
    let linker_var = format!(
        "CARGO_TARGET_{}_LINKER",
        WINDOWS_TARGET.to_uppercase().replace('-', "_")
    );
    let mut cmd = Command::new(DEBIAN_CARGO);
    cmd.current_dir(root)
        .args(["build", "--release", "-q", "-Zbuild-std=std,panic_abort"])
        .args(["--target", WINDOWS_TARGET, "--target-dir", "target/win64"])
        // Debian's cargo with Debian's rustc, whatever rustup put first on PATH.
        .env("RUSTC", DEBIAN_RUSTC)
        .env_remove("RUSTDOC")
        .env_remove("CARGO")
        .env_remove("RUSTUP_TOOLCHAIN")
        .env("RUSTC_BOOTSTRAP", "1")
        .env(linker_var, MINGW_GCC);
    for p in packages {
        cmd.args(["-p", p]);
    }
    println!(
        "building {} for win64 ({WINDOWS_TARGET}, Debian's rustc, std built from rust-web-src)",
        packages.join(", ")
    );
    status(&mut cmd, "cargo build (win64)")?;
    Ok(root
        .join("target/win64")
        .join(WINDOWS_TARGET)
        .join("release"))
}
