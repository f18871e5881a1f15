//! Checking one built library against its modelDescription.xml and zipping the .fmu.

use crate::standard::Standard;
use crate::toolchain::Platform;
use anyhow::{Context, Result, bail, ensure};
use fmi_export::fmi2::ffi::{fmi2CoSimulation, fmi2Component, fmi2False, fmi2String, fmi2Type};
use fmi_export::fmi3::ffi::{
    fmi3False, fmi3InstantiateCoSimulationTYPE, fmi3InstantiateModelExchangeTYPE,
};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Libraries a shared object loaded into someone else's process may need on Linux: glibc's own
/// (before 2.34 threads, dlopen and clocks were separate libraries of it) and libgcc_s.
const ALLOWED_DEPENDENCIES: [&str; 8] = [
    "linux-vdso",
    "libc.so",
    "libm.so",
    "libpthread.so",
    "libdl.so",
    "librt.so",
    "libgcc_s.so",
    "ld-linux",
];

fn run(program: &str, args: &[&str]) -> Result<String> {
    let out = Command::new(program)
        .args(args)
        .output()
        .with_context(|| format!("running {program}"))?;
    ensure!(
        out.status.success(),
        "{program} {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Every function a binary of ours exports: all of each FMI version it is built for.
fn exports(standards: &[Standard]) -> usize {
    standards.iter().map(|s| s.functions().len()).sum()
}

/// Exactly the 44 fmi2 and/or 75 fmi3 functions of `standards`, and nothing else of ours, in the
/// dynamic symbol table.
pub fn check_exports(lib: &Path, standards: &[Standard]) -> Result<()> {
    let table = run("nm", &["-D", "--defined-only", &lib.to_string_lossy()])?;
    let defined: BTreeSet<&str> = table
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .collect();
    exactly_the_fmi_functions(lib, standards, &defined)
}

fn exactly_the_fmi_functions(
    lib: &Path,
    standards: &[Standard],
    exported: &BTreeSet<&str>,
) -> Result<()> {
    let expected: BTreeSet<&str> = standards
        .iter()
        .flat_map(|s| s.functions().iter().copied())
        .collect();
    let missing: Vec<_> = expected.difference(exported).collect();
    let extra: Vec<_> = exported.difference(&expected).collect();
    ensure!(
        missing.is_empty() && extra.is_empty(),
        "{}: missing {missing:?}, unexpected {extra:?}",
        lib.display()
    );
    Ok(())
}

pub fn check_dependencies(lib: &Path) -> Result<()> {
    let deps = run("ldd", &[&lib.to_string_lossy()])?;
    for line in deps.lines().map(str::trim).filter(|l| !l.is_empty()) {
        ensure!(
            ALLOWED_DEPENDENCIES.iter().any(|a| line.contains(a)),
            "{} depends on more than glibc, libgcc_s and the loader: {line}",
            lib.display()
        );
    }
    Ok(())
}

/// The newest GLIBC symbol version the library needs.
pub fn required_glibc(lib: &Path) -> Result<String> {
    let table = run("objdump", &["-T", &lib.to_string_lossy()])?;
    let newest = table
        .split_whitespace()
        .filter_map(|w| w.trim_start_matches('(').strip_prefix("GLIBC_"))
        .map(|v| version_parts(v.trim_end_matches(')')))
        .filter(|parts| !parts.is_empty())
        .max()
        .unwrap_or_default();
    Ok(newest
        .iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join("."))
}

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    fmi2Type,
    fmi2String,
    fmi2String,
    *const fmi_export::fmi2::ffi::fmi2CallbackFunctions,
    i32,
    i32,
) -> fmi2Component;
type Free = unsafe extern "C" fn(fmi2Component);

/// The binary accepts the GUID (FMI 2.0) or instantiation token (FMI 3.0) its
/// modelDescription.xml states: both come from one build.
pub fn check_guid(lib: &Path, standard: Standard, guid: &str, cs: bool) -> Result<()> {
    if standard == Standard::Fmi3 {
        return check_token(lib, guid, cs);
    }
    let sink = Box::new(fmi_export::fmi2::testkit::LogSink::default());
    let callbacks = fmi_export::fmi2::testkit::callbacks(&sink);
    let guid_c = std::ffi::CString::new(guid)?;
    // SAFETY: loading our own freshly built FMU library and calling its documented entry points.
    unsafe {
        let library = libloading::Library::new(lib)?;
        let instantiate: libloading::Symbol<Instantiate> = library.get(b"fmi2Instantiate")?;
        let free: libloading::Symbol<Free> = library.get(b"fmi2FreeInstance")?;
        let c = instantiate(
            c"check".as_ptr(),
            fmi2CoSimulation,
            guid_c.as_ptr(),
            std::ptr::null(),
            &callbacks,
            fmi2False,
            fmi2False,
        );
        if c.is_null() {
            let log = sink
                .lines
                .lock()
                .map(|l| l.iter().map(|x| x.2.clone()).collect::<Vec<_>>())
                .unwrap_or_default();
            bail!(
                "{} refuses the GUID of its modelDescription.xml: {log:?}",
                lib.display()
            );
        }
        free(c);
    }
    Ok(())
}

/// fmi3InstantiateCoSimulation (`cs`, else fmi3InstantiateModelExchange) with `token` succeeds
/// (the reason goes to stderr if not: no logMessage is given).
fn check_token(lib: &Path, token: &str, cs: bool) -> Result<()> {
    let token = std::ffi::CString::new(token)?;
    let (name, null) = (c"check".as_ptr(), std::ptr::null());
    // SAFETY: loading our own freshly built FMU library and calling its documented entry points.
    unsafe {
        let library = libloading::Library::new(lib)?;
        let free: libloading::Symbol<Free> = library.get(b"fmi3FreeInstance")?;
        let c = if cs {
            let instantiate: libloading::Symbol<fmi3InstantiateCoSimulationTYPE> =
                library.get(b"fmi3InstantiateCoSimulation")?;
            let no = fmi3False;
            let env = std::ptr::null_mut();
            let required = std::ptr::null();
            instantiate(
                name,
                token.as_ptr(),
                null,
                no,
                no,
                no,
                no,
                required,
                0,
                env,
                None,
                None,
            )
        } else {
            let instantiate: libloading::Symbol<fmi3InstantiateModelExchangeTYPE> =
                library.get(b"fmi3InstantiateModelExchange")?;
            let no = fmi3False;
            instantiate(
                name,
                token.as_ptr(),
                null,
                no,
                no,
                std::ptr::null_mut(),
                None,
            )
        };
        ensure!(
            !c.is_null(),
            "{} refuses the instantiation token of its modelDescription.xml",
            lib.display()
        );
        free(c);
    }
    Ok(())
}

/// System DLLs every Windows since 7 has; a DLL of ours may import these and nothing else (no
/// `libgcc_s_seh-1.dll`, no `libwinpthread-1.dll`).
const WINDOWS_SYSTEM_DLLS: [&str; 8] = [
    "kernel32.dll",
    "advapi32.dll",
    "msvcrt.dll",
    "ntdll.dll",
    "userenv.dll",
    "ws2_32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
];

/// A win64 DLL: exactly the fmi2 and fmi3 exports, only system DLLs imported. Returns the imports.
pub fn check_dll(lib: &Path, standards: &[Standard]) -> Result<Vec<String>> {
    let dump = run(
        crate::toolchain::MINGW_OBJDUMP,
        &["-p", &lib.to_string_lossy()],
    )?;
    let imports: Vec<String> = dump
        .lines()
        .filter_map(|l| l.trim().strip_prefix("DLL Name: "))
        .map(str::to_string)
        .collect();
    let foreign: Vec<_> = imports
        .iter()
        .filter(|d| {
            let d = d.to_ascii_lowercase();
            !WINDOWS_SYSTEM_DLLS.contains(&d.as_str()) && !d.starts_with("api-ms-win-")
        })
        .collect();
    ensure!(
        foreign.is_empty(),
        "{} imports DLLs that are not part of Windows: {foreign:?}",
        lib.display()
    );
    let names = dump
        .split("[Ordinal/Name Pointer] Table")
        .nth(1)
        .with_context(|| format!("{} has no export table", lib.display()))?;
    let exported: BTreeSet<&str> = names
        .lines()
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.rsplit(']').next().map(str::trim))
        .collect();
    exactly_the_fmi_functions(lib, standards, &exported)?;
    Ok(imports)
}

/// The glibc the library needs, refused when newer than the floor FMUs are built for.
pub fn check_glibc(lib: &Path) -> Result<String> {
    let glibc = required_glibc(lib)?;
    let floor = crate::toolchain::GLIBC_FLOOR;
    ensure!(
        version_le(&glibc, floor),
        "{} needs glibc {glibc}; FMUs must load on glibc {floor}",
        lib.display()
    );
    Ok(glibc)
}

/// "2.17" as [2, 17], so that versions compare numerically ("2.5" < "2.17").
fn version_parts(v: &str) -> Vec<u32> {
    v.split('.').filter_map(|p| p.parse().ok()).collect()
}

fn version_le(a: &str, b: &str) -> bool {
    version_parts(a) <= version_parts(b)
}

/// One FMU binary: the platform it is for and the built library.
pub struct Binary {
    pub platform: Platform,
    pub path: PathBuf,
}

pub fn package(
    root: &Path,
    (standard, standards): (Standard, &[Standard]),
    id: &str,
    binaries: &[Binary],
    out_dir: &Path,
) -> Result<PathBuf> {
    let xml_path = standard.model_description(root, id);
    let xml = std::fs::read_to_string(&xml_path)
        .with_context(|| format!("reading {}", xml_path.display()))?;
    let doc = roxmltree::Document::parse(&xml)
        .with_context(|| format!("parsing {}", xml_path.display()))?;
    let root_el = doc.root_element();
    let guid = root_el
        .attribute(standard.token_attribute())
        .with_context(|| format!("modelDescription has no {}", standard.token_attribute()))?;
    let cs = root_el.children().any(|n| n.has_tag_name("CoSimulation"));
    let model_id = root_el
        .children()
        .find(|n| n.has_tag_name("CoSimulation") || n.has_tag_name("ModelExchange"))
        .and_then(|n| n.attribute("modelIdentifier"))
        .context("modelDescription has no CoSimulation or ModelExchange modelIdentifier")?;
    ensure!(
        model_id == id,
        "{}: modelIdentifier {model_id}, expected {id}",
        xml_path.display()
    );
    let mut platforms = Vec::new();
    let mut entries = Vec::new();
    for binary in binaries {
        let lib = &binary.path;
        let (file, summary) = match binary.platform {
            Platform::Linux64 => {
                check_exports(lib, standards)?;
                check_dependencies(lib)?;
                check_guid(lib, standard, guid, cs)?;
                let glibc = check_glibc(lib)?;
                let floor = crate::toolchain::GLIBC_FLOOR;
                platforms.push(format!("linux64 (x86_64, glibc &gt;= {floor})"));
                (
                    format!(
                        "binaries/{}/{id}.so",
                        standard.binary_folder(binary.platform)
                    ),
                    format!(
                        "linux64: {} exports, glibc and libgcc_s only, needs glibc {glibc}",
                        exports(standards)
                    ),
                )
            }
            Platform::Win64 => {
                let imports = check_dll(lib, standards)?;
                platforms.push("win64 (x86_64, Windows 7 and later)".to_string());
                (
                    format!(
                        "binaries/{}/{id}.dll",
                        standard.binary_folder(binary.platform)
                    ),
                    format!(
                        "win64: {} exports, imports {}",
                        exports(standards),
                        imports.join(" ")
                    ),
                )
            }
        };
        let bytes = std::fs::read(lib).with_context(|| format!("reading {}", lib.display()))?;
        println!("  {id} {summary}, {} bytes", bytes.len());
        entries.push((file, bytes));
    }
    let fragment_path = root.join(format!("modelDescription/{id}.doc.html"));
    let fragment = std::fs::read_to_string(&fragment_path)
        .with_context(|| format!("reading {}", fragment_path.display()))?;
    let html = crate::docs::index_html(&doc, standard, &fragment, &platforms.join(", "));

    let path = out_dir.join(format!("{id}.fmu"));
    let file = std::fs::File::create(&path)?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", options)?;
    zip.write_all(xml.as_bytes())?;
    for (name, bytes) in &entries {
        zip.start_file(name.as_str(), options)?;
        zip.write_all(bytes)?;
    }
    zip.start_file("documentation/index.html", options)?;
    zip.write_all(html.as_bytes())?;
    zip.finish()?;
    println!("  {id}: {} {guid}", standard.token_attribute());
    Ok(path)
}

#[cfg(test)]
mod tests {
    #[test]
    fn versions_compare_numerically() {
        assert!(super::version_le("2.14", "2.17"));
        assert!(super::version_le("2.17", "2.17"));
        assert!(super::version_le("2.2.5", "2.17"));
        assert!(!super::version_le("2.34", "2.17"));
        assert!(!super::version_le("3.0", "2.17"));
    }

    #[test]
    fn a_binary_built_against_this_machines_glibc_is_refused() {
        // Debian 12's own programs bind symbols of glibc 2.34 and later.
        let err = super::check_glibc(std::path::Path::new("/bin/ls")).unwrap_err();
        assert!(
            err.to_string().contains("FMUs must load on glibc 2.17"),
            "{err}"
        );
    }
}
