//! Unpacking FMU and SSP archives (zip) into a temporary folder. Archives come from users: an entry
//! whose name would land outside the folder (`../`, an absolute path, a drive letter) is refused by
//! name before anything is written.

use anyhow::{Context, Result, bail};
use std::io::Read;
use std::path::{Component, Path, PathBuf};

/// Largest total size unpacked (a zip bomb stops here with a message, not a full disk).
const MAX_UNPACKED: u64 = 8 << 30;

/// The entry's path inside the folder, or why it is refused.
fn safe_path(name: &str) -> Result<PathBuf, &'static str> {
    if name.contains('\0') {
        return Err("contains a NUL byte");
    }
    let normalized = name.replace('\\', "/");
    let path = Path::new(&normalized);
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::Normal(p) => {
                if p.to_string_lossy().contains(':') {
                    return Err("names a drive or stream (`:`)");
                }
                out.push(p)
            }
            Component::CurDir => {}
            Component::ParentDir => return Err("climbs out of the archive (`..`)"),
            Component::RootDir | Component::Prefix(_) => return Err("is an absolute path"),
        }
    }
    Ok(out)
}

/// Unpack `archive` into a new temporary folder.
pub fn unpack(archive: &Path, prefix: &str) -> Result<tempfile::TempDir> {
    unpack_where(archive, prefix, &|_| true)
}

/// Unpack the entries of `archive` whose (checked) path `wanted` says yes to.
pub fn unpack_where(
    archive: &Path,
    prefix: &str,
    wanted: &dyn Fn(&Path) -> bool,
) -> Result<tempfile::TempDir> {
    let file =
        std::fs::File::open(archive).with_context(|| format!("opening {}", archive.display()))?;
    let mut zip = zip::ZipArchive::new(file)
        .with_context(|| format!("{} is not a zip archive", archive.display()))?;
    let dir = tempfile::Builder::new().prefix(prefix).tempdir()?;
    let mut total = 0u64;
    for i in 0..zip.len() {
        let mut entry = zip
            .by_index(i)
            .with_context(|| format!("{}: entry {i} is unreadable", archive.display()))?;
        let name = entry
            .name()
            .map(|n| n.to_string())
            .unwrap_or_else(|_| String::from_utf8_lossy(entry.name_raw()).into_owned());
        let relative = safe_path(&name).map_err(|why| {
            anyhow::anyhow!(
                "{}: the entry `{name}` {why}; refusing to unpack it",
                archive.display()
            )
        })?;
        if relative.as_os_str().is_empty() || !wanted(&relative) {
            continue;
        }
        let target = dir.path().join(&relative);
        if entry.is_dir() {
            std::fs::create_dir_all(&target)?;
            continue;
        }
        if entry.is_symlink() {
            bail!(
                "{}: the entry `{name}` is a symbolic link; refusing to unpack it",
                archive.display()
            );
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent)?;
        }
        let mut out = std::fs::File::create(&target)
            .with_context(|| format!("{}: writing `{name}`", archive.display()))?;
        let room = MAX_UNPACKED.saturating_sub(total);
        let copied = std::io::copy(&mut (&mut entry).take(room + 1), &mut out)
            .with_context(|| format!("{}: unpacking `{name}`", archive.display()))?;
        total += copied;
        if total > MAX_UNPACKED {
            bail!(
                "{}: unpacks to more than {} GiB; refusing it",
                archive.display(),
                MAX_UNPACKED >> 30
            );
        }
    }
    Ok(dir)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn zip_with(names: &[&str]) -> tempfile::NamedTempFile {
        let file = tempfile::NamedTempFile::new().unwrap();
        let mut w = zip::ZipWriter::new(file.reopen().unwrap());
        for n in names {
            w.start_file(*n, zip::write::SimpleFileOptions::default())
                .unwrap();
            w.write_all(b"x").unwrap();
        }
        w.finish().unwrap();
        file
    }

    #[test]
    fn unpacks_only_the_wanted_entries() {
        let z = zip_with(&["keep/a", "skip/b", "c"]);
        let dir = unpack_where(z.path(), "t", &|p| !p.starts_with("skip")).unwrap();
        assert!(dir.path().join("keep/a").exists() && dir.path().join("c").exists());
        assert!(!dir.path().join("skip").exists());
    }

    #[test]
    fn unpacks_nested_entries() {
        let z = zip_with(&["a.txt", "dir/b.txt", "./c.txt"]);
        let dir = unpack(z.path(), "t").unwrap();
        assert!(dir.path().join("dir/b.txt").exists() && dir.path().join("c.txt").exists());
    }

    #[test]
    fn refuses_entries_that_leave_the_folder() {
        for bad in ["../evil", "a/../../evil", "/abs", "C:/x", "a\\..\\..\\x"] {
            let z = zip_with(&["ok", bad]);
            let e = format!("{:#}", unpack(z.path(), "t").unwrap_err());
            assert!(e.contains(bad) && e.contains("refusing"), "{bad}: {e}");
        }
    }

    #[test]
    fn refuses_what_is_not_a_zip() {
        let f = tempfile::NamedTempFile::new().unwrap();
        std::fs::write(f.path(), b"not a zip").unwrap();
        assert!(format!("{:#}", unpack(f.path(), "t").unwrap_err()).contains("not a zip"));
    }
}
