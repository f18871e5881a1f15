//! Filling the cache from upstream: download (curl, or a plain copy for `file:` URLs), verify by
//! SHA-256 or commit hash before anything is unpacked, take the dataset's files, and move them into
//! place in one rename, so that a cache folder is either complete and verified or absent.

use crate::{Dataset, Source, hex, sha256_file};
use anyhow::{Context, Result, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The file inside a dataset's cache folder that records which pin made it.
const PIN_FILE: &str = ".pin";

/// What makes a fetch of `set` valid: its source and the hash it was verified against.
pub fn pin(set: &Dataset) -> String {
    match set.source {
        Source::Archive {
            url,
            sha256,
            select,
        } => format!("archive {url} sha256 {sha256} {}*{}", select.0, select.1),
        Source::Git { url, commit, .. } => format!("git {url} {commit}"),
    }
}

/// Did a verified fetch of today's pin of dataset `name` complete into `cache`?
pub fn is_complete(cache: &Path, name: &str) -> bool {
    let Some(set) = crate::dataset(name) else {
        return false;
    };
    std::fs::read_to_string(cache.join(name).join(PIN_FILE)).is_ok_and(|p| p.trim() == pin(set))
}

/// Fetch `set` into `cache/<name>` (replacing an older fetch); returns the folder.
pub fn fetch(set: &Dataset, cache: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(cache).with_context(|| format!("creating {}", cache.display()))?;
    let staging = cache.join(format!(".{}.partial", set.name));
    remove(&staging)?;
    std::fs::create_dir_all(&staging)?;
    let filled = match set.source {
        Source::Archive {
            url,
            sha256,
            select,
        } => download_verified(url, sha256, cache).and_then(|archive| {
            unpack_selected(&archive, select, &staging).with_context(|| format!("unpacking {url}"))
        }),
        Source::Git { url, commit, files } => checkout_files(url, commit, files, cache, &staging),
    };
    match filled {
        Ok(0) => {
            remove(&staging)?;
            bail!("{}: the verified source holds none of its files", set.name);
        }
        Err(e) => {
            remove(&staging)?;
            return Err(e);
        }
        Ok(_) => {}
    }
    std::fs::write(staging.join(PIN_FILE), pin(set))?;
    let target = cache.join(set.name);
    remove(&target)?;
    std::fs::rename(&staging, &target)
        .with_context(|| format!("moving the fetched files to {}", target.display()))?;
    Ok(target)
}

fn remove(path: &Path) -> Result<()> {
    if path.exists() {
        std::fs::remove_dir_all(path).with_context(|| format!("removing {}", path.display()))?;
    }
    Ok(())
}

/// The archive at `url` in `cache/.downloads`, downloaded unless a verified copy is there; a
/// download whose SHA-256 differs is deleted and refused.
pub fn download_verified(url: &str, sha256: &str, cache: &Path) -> Result<PathBuf> {
    let downloads = cache.join(".downloads");
    std::fs::create_dir_all(&downloads)?;
    let name = url
        .rsplit('/')
        .next()
        .filter(|n| !n.is_empty())
        .unwrap_or("download");
    let file = downloads.join(format!("{sha256}-{name}"));
    if file.exists() && sha256_file(&file)? == sha256 {
        return Ok(file);
    }
    let part = downloads.join(format!("{sha256}-{name}.part"));
    let _ = std::fs::remove_file(&part);
    download(url, &part)?;
    let got = sha256_file(&part)?;
    if got != sha256 {
        let _ = std::fs::remove_file(&part);
        bail!("{url}: SHA-256 is {got}, the pin says {sha256}: the download is refused");
    }
    std::fs::rename(&part, &file)?;
    Ok(file)
}

/// `url` into `out`: `file:` URLs and plain paths are copied, the rest goes through curl.
fn download(url: &str, out: &Path) -> Result<()> {
    if let Some(path) = url
        .strip_prefix("file://")
        .or((!url.contains("://")).then_some(url))
    {
        std::fs::copy(path, out).with_context(|| format!("copying {path}"))?;
        return Ok(());
    }
    eprintln!("downloading {url}");
    let status = Command::new("curl")
        .args(["--fail", "--silent", "--show-error", "--location"])
        .args([
            "--connect-timeout",
            "15",
            "--max-time",
            "900",
            "--retry",
            "2",
        ])
        .arg("--output")
        .arg(out)
        .arg(url)
        .status()
        .context("running curl (install it, e.g. apt-get install curl)")?;
    if !status.success() {
        let _ = std::fs::remove_file(out);
        bail!("downloading {url} failed (curl: {status}): the upstream is not reachable from here");
    }
    Ok(())
}

/// Entries `<prefix>*<suffix>` of the zip (directly under the prefix) into `dir`; returns how many.
fn unpack_selected(archive: &Path, (prefix, suffix): (&str, &str), dir: &Path) -> Result<usize> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(archive)?)?;
    let mut count = 0;
    for i in 0..zip.len() {
        let mut entry = zip.by_index(i)?;
        let name = entry.name()?.to_string();
        let Some(rest) = name.strip_prefix(prefix) else {
            continue;
        };
        // One level only, a plain file name: nothing can climb out of `dir`.
        if rest.is_empty() || rest.contains(['/', '\\']) || rest.starts_with('.') {
            continue;
        }
        if !rest.ends_with(suffix) && rest != "LICENSE.txt" {
            continue;
        }
        let mut out = std::fs::File::create(dir.join(rest))?;
        std::io::copy(&mut entry, &mut out)?;
        count += usize::from(rest.ends_with(suffix));
    }
    Ok(count)
}

fn git(args: &[&str], dir: &Path) -> Result<String> {
    let out = Command::new("git")
        .args(args)
        .current_dir(dir)
        .output()
        .context("running git")?;
    if !out.status.success() {
        bail!(
            "git {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        );
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

/// The commit of `url`, checked out shallowly, verified by its hash; the listed files copied into
/// `dir` (by base name), each verified by its SHA-256 where the pin gives one.
fn checkout_files(
    url: &str,
    commit: &str,
    files: &[(&str, &str)],
    cache: &Path,
    dir: &Path,
) -> Result<usize> {
    let clone = cache.join(format!(".git-{commit}"));
    remove(&clone)?;
    std::fs::create_dir_all(&clone)?;
    eprintln!("fetching {url} at {commit}");
    let result = (|| -> Result<usize> {
        git(&["init", "-q"], &clone)?;
        git(&["fetch", "-q", "--depth", "1", url, commit], &clone).with_context(|| {
            format!("{url}: the upstream is not reachable from here, or has no commit {commit}")
        })?;
        git(
            &[
                "-c",
                "advice.detachedHead=false",
                "checkout",
                "-q",
                "FETCH_HEAD",
            ],
            &clone,
        )?;
        let head = git(&["rev-parse", "HEAD"], &clone)?;
        if head != commit {
            bail!("{url}: fetched commit {head}, the pin says {commit}: refused");
        }
        let mut count = 0;
        for (path, sha256) in files {
            let source = clone.join(path);
            if !sha256.is_empty() {
                let got =
                    sha256_file(&source).with_context(|| format!("{url}@{commit}: {path}"))?;
                if got != *sha256 {
                    bail!(
                        "{url}@{commit}: {path} has SHA-256 {got}, the pin says {sha256}: refused"
                    );
                }
                count += 1;
            }
            let name = Path::new(path).file_name().context("a file name")?;
            std::fs::copy(&source, dir.join(name))
                .with_context(|| format!("{url}@{commit}: {path}"))?;
        }
        Ok(count)
    })();
    remove(&clone)?;
    result
}

/// SHA-256 of a byte string, in hex (for tests that make archives).
pub fn sha256_bytes(bytes: &[u8]) -> String {
    use sha2::Digest;
    hex(&sha2::Sha256::digest(bytes))
}
