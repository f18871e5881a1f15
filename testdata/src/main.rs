//! `testdata`: where the third-party test FMUs are, and fetching them.
//!
//! ```text
//! testdata status                 each dataset: where it was found, or missing
//! testdata locate PATH...         JSON {PATH: {"path": ...} | {"missing": reason}} (the Python tests use it)
//! testdata fetch [--missing] [NAME...]   fetch into target/testdata (--missing: only those found nowhere)
//! testdata sources                each dataset's upstream, pin and licence
//! testdata require PATH           what a test does: the path, or a skip report (CI=true: a failure)
//! ```

use std::process::ExitCode;
use testdata::{DATASETS, Dataset, Source, cache, fetch, locate, roots};

/// The root a dataset is found in, if any.
fn found_in(set: &Dataset) -> Option<String> {
    let cache = cache();
    roots().into_iter().find_map(|(root, label)| {
        let complete = root != cache || fetch::is_complete(&root, set.name);
        (complete && root.join(set.name).is_dir())
            .then(|| format!("{label} ({})", root.join(set.name).display()))
    })
}

fn status() -> ExitCode {
    for set in DATASETS {
        match found_in(set) {
            Some(where_) => println!("{}: {where_}", set.name),
            None => println!(
                "{}: missing (fetch with `{}`)",
                set.name,
                testdata::FETCH_COMMAND
            ),
        }
    }
    ExitCode::SUCCESS
}

fn sources() -> ExitCode {
    for set in DATASETS {
        let from = match set.source {
            Source::Archive {
                url,
                sha256,
                select,
            } => {
                format!(
                    "{url} (SHA-256 {sha256}), entries {}*{}",
                    select.0, select.1
                )
            }
            Source::Git { url, commit, files } => format!(
                "{url} at commit {commit}: {}",
                files.iter().map(|f| f.0).collect::<Vec<_>>().join(", ")
            ),
        };
        println!(
            "{}: {}; licence {}; from {from}",
            set.name, set.what, set.licence
        );
    }
    ExitCode::SUCCESS
}

fn locate_json(paths: &[String]) -> ExitCode {
    let mut out = serde_json::Map::new();
    for p in paths {
        let answer = match locate(p) {
            Ok(path) => serde_json::json!({ "path": path.display().to_string() }),
            Err(why) => serde_json::json!({ "missing": why }),
        };
        out.insert(p.clone(), answer);
    }
    println!("{}", serde_json::Value::Object(out));
    ExitCode::SUCCESS
}

fn fetch_sets(args: &[String]) -> ExitCode {
    let only_missing = args.iter().any(|a| a == "--missing");
    let names: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    if let Some(bad) = names.iter().find(|n| testdata::dataset(n).is_none()) {
        eprintln!("testdata: no dataset `{bad}` (see `testdata sources`)");
        return ExitCode::from(2);
    }
    let mut failed = 0;
    for set in DATASETS
        .iter()
        .filter(|s| names.is_empty() || names.iter().any(|n| *n == s.name))
    {
        if only_missing && let Some(where_) = found_in(set) {
            println!("{}: present in {where_}", set.name);
            continue;
        }
        match fetch::fetch(set, &cache()) {
            Ok(dir) => println!("{}: fetched and verified into {}", set.name, dir.display()),
            Err(e) => {
                eprintln!("{}: not fetched: {e:#}", set.name);
                failed += 1;
            }
        }
    }
    if failed > 0 {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("status") => status(),
        Some("sources") => sources(),
        Some("locate") => locate_json(&args[1..]),
        Some("fetch") => fetch_sets(&args[1..]),
        Some("require") if args.len() == 2 => {
            match std::panic::catch_unwind(|| testdata::require(&args[1])) {
                Ok(Some(path)) => {
                    println!("{}", path.display());
                    ExitCode::SUCCESS
                }
                Ok(None) => ExitCode::SUCCESS,
                Err(_) => ExitCode::FAILURE,
            }
        }
        _ => {
            eprintln!(
                "usage: testdata status | sources | locate PATH... | fetch [--missing] [NAME...]"
            );
            ExitCode::from(2)
        }
    }
}
