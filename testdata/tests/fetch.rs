//! The fetch-and-verify path against a loopback HTTP server serving a good and a corrupted archive,
//! and against a local git repository: only verified bytes reach the cache.

use std::io::{Read, Write};
use std::net::TcpListener;
use std::path::Path;
use std::process::Command;
use testdata::fetch::{fetch, sha256_bytes};
use testdata::{Dataset, Source};

fn leak(s: String) -> &'static str {
    Box::leak(s.into_boxed_str())
}

fn archive() -> Vec<u8> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = zip::write::SimpleFileOptions::default();
    for (name, body) in [
        ("2.0/A.fmu", "first"),
        ("2.0/B.fmu", "second"),
        ("2.0/LICENSE.txt", "licence"),
        ("2.0/nested/C.fmu", "not one level down"),
        ("2.0/notes.md", "not selected"),
        ("3.0/A.fmu", "other version"),
    ] {
        zip.start_file(name, options).unwrap();
        zip.write_all(body.as_bytes()).unwrap();
    }
    zip.finish().unwrap().into_inner()
}

/// Serves `/good.zip` and `/bad.zip` (one byte changed) on 127.0.0.1 for at most `requests`
/// requests, each with a read timeout; everything else is 404.
fn serve(good: Vec<u8>, requests: usize) -> u16 {
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let mut bad = good.clone();
    let middle = bad.len() / 2;
    bad[middle] ^= 0xff;
    std::thread::spawn(move || {
        for stream in listener.incoming().take(requests) {
            let Ok(mut stream) = stream else { continue };
            stream
                .set_read_timeout(Some(std::time::Duration::from_secs(5)))
                .unwrap();
            let mut request = [0u8; 2048];
            let n = stream.read(&mut request).unwrap_or(0);
            let line = String::from_utf8_lossy(&request[..n]).to_string();
            let body: Option<&[u8]> = if line.starts_with("GET /good.zip ") {
                Some(&good)
            } else if line.starts_with("GET /bad.zip ") {
                Some(&bad)
            } else {
                None
            };
            let head = match body {
                Some(b) => format!(
                    "HTTP/1.1 200 OK\r\nContent-Length: {}\r\nConnection: close\r\n\r\n",
                    b.len()
                ),
                None => "HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
                    .to_string(),
            };
            let _ = stream.write_all(head.as_bytes());
            let _ = stream.write_all(body.unwrap_or(&[]));
        }
    });
    port
}

fn archive_set(name: &str, url: String, sha256: String) -> Dataset {
    Dataset {
        name: leak(name.to_string()),
        what: "test",
        licence: "none",
        source: Source::Archive {
            url: leak(url),
            sha256: leak(sha256),
            select: ("2.0/", ".fmu"),
        },
    }
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_good_archive_is_verified_and_unpacked_a_corrupted_one_refused() {
    let good = archive();
    let sha = sha256_bytes(&good);
    let port = serve(good, 8);
    let cache = tempfile::tempdir().unwrap();

    let set = archive_set(
        "good",
        format!("http://127.0.0.1:{port}/good.zip"),
        sha.clone(),
    );
    let dir = fetch(&set, cache.path()).expect("the good archive is fetched");
    assert_eq!(names(&dir), [".pin", "A.fmu", "B.fmu", "LICENSE.txt"]);
    assert_eq!(std::fs::read_to_string(dir.join("A.fmu")).unwrap(), "first");
    assert_eq!(
        std::fs::read_to_string(dir.join(".pin")).unwrap(),
        testdata::fetch::pin(&set)
    );

    let bad = archive_set(
        "bad",
        format!("http://127.0.0.1:{port}/bad.zip"),
        sha.clone(),
    );
    let err = format!("{:#}", fetch(&bad, cache.path()).unwrap_err());
    assert!(
        err.contains("SHA-256 is") && err.contains(&sha) && err.contains("refused"),
        "{err}"
    );
    assert!(
        !cache.path().join("bad").exists(),
        "nothing of a refused archive is kept"
    );
    let leftovers: Vec<String> = names(&cache.path().join(".downloads"))
        .into_iter()
        .filter(|n| n.contains("bad.zip"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");

    let missing = archive_set("gone", format!("http://127.0.0.1:{port}/gone.zip"), sha);
    let err = format!("{:#}", fetch(&missing, cache.path()).unwrap_err());
    assert!(err.contains("not reachable"), "{err}");
    assert!(!cache.path().join("gone").exists());
}

#[test]
fn a_verified_download_is_reused_and_a_refetch_replaces_the_folder() {
    let good = archive();
    let sha = sha256_bytes(&good);
    let port = serve(good, 1);
    let cache = tempfile::tempdir().unwrap();
    let set = archive_set("twice", format!("http://127.0.0.1:{port}/good.zip"), sha);
    fetch(&set, cache.path()).unwrap();
    std::fs::write(cache.path().join("twice/stale.fmu"), "old").unwrap();
    // The server answers one request only: the second fetch must use the verified download.
    let dir = fetch(&set, cache.path()).unwrap();
    assert_eq!(names(&dir), [".pin", "A.fmu", "B.fmu", "LICENSE.txt"]);
}

fn git(dir: &Path, args: &[&str]) -> String {
    let out = Command::new("git")
        .args([
            "-c",
            "user.name=t",
            "-c",
            "user.email=t@t",
            "-c",
            "init.defaultBranch=main",
        ])
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

#[test]
fn a_git_pin_is_verified_by_commit_and_file_hashes() {
    let upstream = tempfile::tempdir().unwrap();
    let repo = upstream.path();
    git(repo, &["init", "-q"]);
    std::fs::create_dir_all(repo.join("data")).unwrap();
    std::fs::write(repo.join("data/M.fmu"), "model").unwrap();
    std::fs::write(repo.join("LICENSE"), "MIT").unwrap();
    git(repo, &["add", "."]);
    git(repo, &["commit", "-q", "-m", "one"]);
    let commit = git(repo, &["rev-parse", "HEAD"]);
    // Shallow fetches of a commit by hash need the server to allow it.
    git(repo, &["config", "uploadpack.allowAnySHA1InWant", "true"]);
    let url = format!("file://{}", repo.display());
    let make = |commit: &str, sha: &str| Dataset {
        name: "repo",
        what: "test",
        licence: "none",
        source: Source::Git {
            url: leak(url.clone()),
            commit: leak(commit.to_string()),
            files: Box::leak(
                vec![("data/M.fmu", leak(sha.to_string())), ("LICENSE", "")].into_boxed_slice(),
            ),
        },
    };
    let cache = tempfile::tempdir().unwrap();
    let dir = fetch(&make(&commit, &sha256_bytes(b"model")), cache.path()).unwrap();
    assert_eq!(names(&dir), [".pin", "LICENSE", "M.fmu"]);

    let err = format!(
        "{:#}",
        fetch(&make(&commit, &sha256_bytes(b"other")), cache.path()).unwrap_err()
    );
    assert!(
        err.contains("data/M.fmu has SHA-256") && err.contains("refused"),
        "{err}"
    );
    let unknown = "0123456789abcdef0123456789abcdef01234567";
    let err = format!(
        "{:#}",
        fetch(&make(unknown, &sha256_bytes(b"model")), cache.path()).unwrap_err()
    );
    assert!(err.contains(unknown), "{err}");
    // The earlier good fetch is replaced only by a verified one: it is still there.
    assert!(cache.path().join("repo/M.fmu").exists());
}

#[test]
fn lookup_order_and_missing_data_message() {
    // Unknown datasets are named with the known ones; a missing file names the fetch command.
    let err = testdata::locate("nothing/X.fmu").unwrap_err();
    assert!(err.contains("reference-fmus"), "{err}");
    let err = testdata::locate("reference-fmus/NoSuchModel.fmu").unwrap_err();
    assert!(
        err.contains(testdata::FETCH_COMMAND) && err.contains("../shared/thirdparty"),
        "{err}"
    );
}

#[test]
fn the_environment_variable_comes_first_and_locate_answers_json() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(dir.path().join("reference-fmus")).unwrap();
    std::fs::write(dir.path().join("reference-fmus/Only.fmu"), "x").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_testdata"))
        .args([
            "locate",
            "reference-fmus/Only.fmu",
            "reference-fmus/Absent.fmu",
        ])
        .env(testdata::ENV_VAR, dir.path())
        .output()
        .unwrap();
    assert!(out.status.success());
    let answer: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let found = answer["reference-fmus/Only.fmu"]["path"].as_str().unwrap();
    assert_eq!(
        Path::new(found),
        dir.path()
            .join("reference-fmus/Only.fmu")
            .canonicalize()
            .unwrap()
    );
    let missing = answer["reference-fmus/Absent.fmu"]["missing"]
        .as_str()
        .unwrap();
    assert!(
        missing.contains(&format!("${}", testdata::ENV_VAR)),
        "{missing}"
    );
    assert!(missing.contains(testdata::FETCH_COMMAND), "{missing}");
}

#[test]
fn missing_data_is_a_named_skip_and_a_failure_under_ci() {
    let empty = tempfile::tempdir().unwrap();
    let require = |ci: Option<&str>| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_testdata"));
        c.args(["require", "reference-fmus/NoSuchModel.fmu"])
            .env(testdata::ENV_VAR, empty.path())
            .env_remove("CI");
        if let Some(ci) = ci {
            c.env("CI", ci);
        }
        c.output().unwrap()
    };
    let skip = require(None);
    assert!(skip.status.success());
    let err = String::from_utf8_lossy(&skip.stderr);
    assert!(
        err.starts_with("SKIPPED main: test data reference-fmus/NoSuchModel.fmu not found"),
        "{err}"
    );
    assert!(err.contains(testdata::FETCH_COMMAND), "{err}");
    let fail = require(Some("true"));
    assert!(!fail.status.success());
    let err = String::from_utf8_lossy(&fail.stderr);
    assert!(err.contains("CI=true: test data is required"), "{err}");
}
