//! Checking one built library against its modelDescription.xml and zipping the .fmu.

use anyhow::{Context, Result, bail, ensure};
use fmi2_slave::ffi::{fmi2CoSimulation, fmi2Component, fmi2False, fmi2String, fmi2Type};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Libraries a shared object loaded into someone else's process may need on Linux.
const ALLOWED_DEPENDENCIES: [&str; 5] = [
    "linux-vdso",
    "libc.so",
    "libm.so",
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

/// Exactly the 34 fmi2 functions, and nothing else of ours, in the dynamic symbol table.
pub fn check_exports(lib: &Path) -> Result<()> {
    let table = run("nm", &["-D", "--defined-only", &lib.to_string_lossy()])?;
    let defined: BTreeSet<&str> = table
        .lines()
        .filter_map(|l| l.split_whitespace().nth(2))
        .collect();
    let expected: BTreeSet<&str> = fmi2_slave::ffi::FMI2_CS_FUNCTIONS.into_iter().collect();
    let missing: Vec<_> = expected.difference(&defined).collect();
    let extra: Vec<_> = defined.difference(&expected).collect();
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
            "{} depends on more than libc, libm, libgcc_s and the loader: {line}",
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
        .filter_map(|v| {
            let parts: Vec<u32> = v
                .trim_end_matches(')')
                .split('.')
                .filter_map(|p| p.parse().ok())
                .collect();
            (!parts.is_empty()).then_some(parts)
        })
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
    *const fmi2_slave::ffi::fmi2CallbackFunctions,
    i32,
    i32,
) -> fmi2Component;
type Free = unsafe extern "C" fn(fmi2Component);

/// The binary accepts the GUID its modelDescription.xml states: both come from one build.
pub fn check_guid(lib: &Path, guid: &str) -> Result<()> {
    let sink = Box::new(fmi2_slave::testkit::LogSink::default());
    let callbacks = fmi2_slave::testkit::callbacks(&sink);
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

pub fn package(root: &Path, id: &str, lib: &Path, out_dir: &Path) -> Result<PathBuf> {
    let xml_path = root.join(format!("modelDescription/{id}.xml"));
    let xml = std::fs::read_to_string(&xml_path)
        .with_context(|| format!("reading {}", xml_path.display()))?;
    let doc = roxmltree::Document::parse(&xml)
        .with_context(|| format!("parsing {}", xml_path.display()))?;
    let root_el = doc.root_element();
    let guid = root_el
        .attribute("guid")
        .context("modelDescription has no guid")?;
    let model_id = root_el
        .children()
        .find(|n| n.has_tag_name("CoSimulation"))
        .and_then(|n| n.attribute("modelIdentifier"))
        .context("modelDescription has no CoSimulation modelIdentifier")?;
    ensure!(
        model_id == id,
        "{}: modelIdentifier {model_id}, expected {id}",
        xml_path.display()
    );
    check_exports(lib)?;
    check_dependencies(lib)?;
    check_guid(lib, guid)?;
    let glibc = required_glibc(lib)?;
    let fragment_path = root.join(format!("modelDescription/{id}.doc.html"));
    let fragment = std::fs::read_to_string(&fragment_path)
        .with_context(|| format!("reading {}", fragment_path.display()))?;
    let html = crate::docs::index_html(&doc, &fragment, &glibc);

    let path = out_dir.join(format!("{id}.fmu"));
    let file = std::fs::File::create(&path)?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", options)?;
    zip.write_all(xml.as_bytes())?;
    zip.start_file(format!("binaries/linux64/{id}.so"), options)?;
    zip.write_all(&std::fs::read(lib)?)?;
    zip.start_file("documentation/index.html", options)?;
    zip.write_all(html.as_bytes())?;
    zip.finish()?;
    println!(
        "  {id}: 34 fmi2 exports, libc/libm/libgcc_s only, GUID {guid}, needs glibc >= {glibc}"
    );
    Ok(path)
}
