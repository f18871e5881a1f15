//! The `cosim` binary as a user runs it, on the packaged FMUs (target/fmu, built by build-tools).
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fmu_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
    assert!(
        dir.join("SphereRobot.ssp").exists(),
        "target/fmu/SphereRobot.ssp is missing: run cargo run --release -p build-tools -- package first"
    );
    dir.canonicalize().unwrap()
}

fn cosim(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(args)
        .output()
        .expect("cosim runs")
}

fn ok(args: &[&str]) -> String {
    let out = cosim(args);
    assert!(
        out.status.success(),
        "cosim {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A refusal: non-zero exit, the expected words, and no panic or backtrace.
fn refused(args: &[&str], expect: &[&str]) -> String {
    let out = cosim(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "cosim {args:?} should fail");
    assert_eq!(out.status.code(), Some(1), "{err}");
    for e in expect {
        assert!(err.contains(e), "stderr lacks `{e}`:\n{err}");
    }
    assert!(
        !err.contains("panicked")
            && !err.contains("RUST_BACKTRACE")
            && !err.contains("internal error"),
        "{err}"
    );
    err
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    (header, rows)
}

fn col(header: &[String], rows: &[Vec<f64>], name: &str) -> Vec<f64> {
    let i = header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name}"));
    rows.iter().map(|r| r[i]).collect()
}

#[test]
fn run_writes_every_communication_point() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run.csv");
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let stdout = ok(&[
        "run",
        ssp.to_str().unwrap(),
        "--stop",
        "3",
        "--step",
        "0.01",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        stdout.contains("Gauss-Seidel order: plant, controller"),
        "{stdout}"
    );
    let (header, rows) = read_csv(&out);
    assert_eq!(header[0], "time");
    assert!(
        header.contains(&"plant.x".to_string())
            && header.contains(&"controller.motor1_speed".to_string())
    );
    assert_eq!(
        header.len(),
        1 + 5 + 13,
        "time, the plant's 5 and the controller's 13 outputs"
    );
    assert_eq!(rows.len(), 301);
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r[0], k as f64 * 0.01, "t_k = k h from the step count");
    }
    // The SSP's start values: the circle scenario's initial state.
    assert_eq!(col(&header, &rows, "plant.x")[0], 2.5);
}

#[test]
fn run_without_out_records_nothing_and_reports_the_timing() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let out = Command::new(env!("CARGO_BIN_EXE_cosim"))
        .args(["run", ssp.to_str().unwrap(), "--stop", "3"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("300 steps of 0.01 s") && stdout.contains("ns per step"),
        "{stdout}"
    );
    assert!(stdout.contains("not recorded (no --out)"), "{stdout}");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file written"
    );
    refused(
        &[
            "run",
            ssp.to_str().unwrap(),
            "--stop",
            "3",
            "--record",
            "plant.x",
        ],
        &["--record needs --out"],
    );
}

#[test]
fn set_and_record_and_jacobi() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let out = dir.path().join("a.csv");
    ok(&[
        "run",
        ssp.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.1",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "plant.x0=1.25",
        "--set",
        "controller.trajectory=1",
        "--record",
        "plant.x,controller.x_ref",
    ]);
    let (header, rows) = read_csv(&out);
    assert_eq!(header, vec!["time", "plant.x", "controller.x_ref"]);
    assert_eq!(rows[0][1], 1.25);
    assert_eq!(rows[0][2], 0.0, "line reference through the origin");
    let gs = dir.path().join("gs.csv");
    let jacobi = dir.path().join("j.csv");
    let s = ssp.to_str().unwrap();
    ok(&[
        "run",
        s,
        "--stop",
        "60",
        "--out",
        gs.to_str().unwrap(),
        "--record",
        "controller.motor1_speed,controller.position_error",
    ]);
    let stdout = ok(&[
        "run",
        s,
        "--stop",
        "60",
        "--out",
        jacobi.to_str().unwrap(),
        "--record",
        "controller.motor1_speed,controller.position_error",
        "--jacobi",
    ]);
    assert!(stdout.contains("Jacobi"));
    let (_, a) = read_csv(&gs);
    let (_, b) = read_csv(&jacobi);
    assert_ne!(a, b, "one step of delay changes the numbers");
    // Jacobi: the plant sees the controller's previous sample: at t_1 it still has w_0 = 0.
    assert_eq!(b[1][1], 0.0);
    assert!(
        b.last().unwrap()[2] < 0.3,
        "the delayed loop still converges: {:?}",
        b.last()
    );
}

#[test]
fn paper_reproduces_the_claims() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let stdout = ok(&[
        "paper",
        "--out-dir",
        dir.path().to_str().unwrap(),
        "--ssp",
        ssp.to_str().unwrap(),
        // The study's own test runs more seeds; here: it is part of the paper run.
        "--noise-seeds",
        "2",
    ]);
    let study = std::fs::read_to_string(dir.path().join("noise_study.csv")).unwrap();
    assert_eq!(
        study.lines().count(),
        1 + 2 * 7 * 2,
        "line and circle, 7 periods, 2 seeds"
    );
    assert!(dir.path().join("noise_study.png").exists());
    assert!(stdout.contains("# Noise study"), "{stdout}");
    for name in ["line", "circle", "line-noise", "circle-noise"] {
        assert!(stdout.contains(name));
        for suffix in ["path", "errors", "motors", "position_error", "phi"] {
            let png = dir.path().join(format!("{name}_{suffix}.png"));
            assert!(
                std::fs::metadata(&png)
                    .map(|m| m.len() > 1000)
                    .unwrap_or(false),
                "{}",
                png.display()
            );
        }
    }
    let md = std::fs::read_to_string(dir.path().join("metrics.md")).unwrap();
    assert!(md.contains("- line: ") && md.contains("- circle: "));
    assert_eq!(md.matches("meets the claim").count(), 2, "{md}");
    // Independently of the master's metrics: from the CSV columns.
    for (name, stop, claim) in [("line", 120.0, 0.035), ("circle", 300.0, 0.03)] {
        let (header, rows) = read_csv(&dir.path().join(format!("{name}.csv")));
        assert_eq!(rows.len(), (stop / 0.01) as usize + 1);
        let t = col(&header, &rows, "time");
        let (ex, ey) = (
            col(&header, &rows, "controller.e_x"),
            col(&header, &rows, "controller.e_y"),
        );
        let steady = (0..t.len())
            .filter(|&k| t[k] >= stop / 2.0)
            .map(|k| ex[k].hypot(ey[k]))
            .fold(0.0, f64::max);
        assert!(steady < claim, "{name}: {steady}");
        for (m, limit, accel) in [
            ("controller.motor1_speed", 3.0, 5.0),
            ("controller.motor2_speed", 1.0, 2.0),
        ] {
            let w = col(&header, &rows, m);
            assert!(w.iter().all(|v| v.abs() <= limit));
            assert!(
                w.windows(2)
                    .all(|p| (p[1] - p[0]).abs() / 0.01 <= accel + 1e-9)
            );
        }
    }
}

fn ssd(
    dir: &Path,
    components: &[(&str, &str)],
    connections: &[(&str, &str, &str, &str)],
) -> PathBuf {
    let fmus = fmu_dir();
    let mut s = String::from(
        r#"<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" version="1.0" name="T"><ssd:System name="T"><ssd:Elements>"#,
    );
    for (name, fmu) in components {
        let path = if fmu.starts_with('/') {
            fmu.to_string()
        } else {
            fmus.join(fmu).display().to_string()
        };
        s.push_str(&format!(
            r#"<ssd:Component name="{name}" source="{path}"/>"#
        ));
    }
    s.push_str("</ssd:Elements><ssd:Connections>");
    for (a, av, b, bv) in connections {
        s.push_str(&format!(r#"<ssd:Connection startElement="{a}" startConnector="{av}" endElement="{b}" endConnector="{bv}"/>"#));
    }
    s.push_str("</ssd:Connections></ssd:System></ssd:SystemStructureDescription>");
    let path = dir.join("system.ssd");
    std::fs::write(&path, s).unwrap();
    path
}

#[test]
fn quiet_prints_nothing_and_a_large_system_is_summarised() {
    let dir = tempfile::tempdir().unwrap();
    let names: Vec<String> = (1..=6).map(|i| format!("p{i}")).collect();
    let components: Vec<(&str, &str)> = names
        .iter()
        .map(|n| (n.as_str(), "SpherePlant.fmu"))
        .collect();
    let system = ssd(dir.path(), &components, &[]);
    let args = [
        "run",
        system.to_str().unwrap(),
        "--stop",
        "0.1",
        "--step",
        "0.01",
    ];
    let said = ok(&args);
    // Six FMUs are more than a handful: one line for all that got the same tolerance.
    assert!(
        said.contains("6 FMUs (p1, p2, p3 and 3 more): no tolerance (none declared"),
        "{said}"
    );
    assert!(!said.contains("p4: no tolerance"), "{said}");
    assert!(said.contains("ns per step"), "{said}");
    let mut quiet = vec!["-q"];
    quiet.extend_from_slice(&args);
    assert_eq!(ok(&quiet), "", "-q prints errors only");
    // A handful or fewer: a line each.
    let two = ssd(dir.path(), &components[..2], &[]);
    let said = ok(&[
        "run",
        two.to_str().unwrap(),
        "--stop",
        "0.1",
        "--step",
        "0.01",
    ]);
    assert!(
        said.contains("p1: no tolerance") && said.contains("p2: no tolerance"),
        "{said}"
    );
}

#[test]
fn refusals_say_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("o.csv");
    let o = out.to_str().unwrap();
    let run = |ssd: &Path, extra: &[&str]| {
        let mut args = vec![
            "run",
            ssd.to_str().unwrap(),
            "--stop",
            "1",
            "--step",
            "0.01",
            "--out",
            o,
        ];
        args.extend_from_slice(extra);
        args.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let check = |args: Vec<String>, expect: &[&str]| {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        refused(&a, expect)
    };
    check(
        vec![
            "run".into(),
            "/nonexistent.ssp".into(),
            "--stop".into(),
            "1".into(),
            "--out".into(),
            o.into(),
        ],
        &["does not exist"],
    );
    let missing = ssd(d, &[("plant", "/nonexistent/Plant.fmu")], &[]);
    check(run(&missing, &[]), &["component plant", "does not exist"]);
    let unknown = ssd(
        d,
        &[
            ("plant", "SpherePlant.fmu"),
            ("controller", "SphereController.fmu"),
        ],
        &[("plant", "xx", "controller", "x")],
    );
    check(
        run(&unknown, &[]),
        &[
            "connection plant.xx -> controller.x",
            "unknown variable `plant.xx`",
        ],
    );
    let types = ssd(
        d,
        &[
            ("plant", "SpherePlant.fmu"),
            ("controller", "SphereController.fmu"),
        ],
        &[("plant", "x", "controller", "trajectory")],
    );
    check(
        run(&types, &[]),
        &[
            "plant.x -> controller.trajectory",
            "an output feeding a parameter",
        ],
    );
    let looped = ssd(
        d,
        &[
            ("c1", "SphereController.fmu"),
            ("c2", "SphereController.fmu"),
        ],
        &[
            ("c1", "motor1_speed", "c2", "x"),
            ("c2", "motor1_speed", "c1", "x"),
        ],
    );
    check(
        run(&looped, &[]),
        // Units are checked before anything runs: rad/s into m is no conversion.
        &[
            "c2.motor1_speed -> c1.x",
            "`rad/s` (s^-1.rad) cannot be converted into `m` (m): different dimensions",
        ],
    );
    let plant = ssd(d, &[("plant", "SpherePlant.fmu")], &[]);
    check(
        run(&plant, &["--set", "plant.nonsense=1"]),
        &["unknown variable `plant.nonsense`", "beta_max"],
    );
    check(
        run(&plant, &["--set", "nobody.x0=1"]),
        &["unknown instance `nobody`"],
    );
    check(
        run(&plant, &["--set", "plant.R=-1"]),
        &[
            "setting start value R = -1",
            "`R` = -1 rejected: R must be > 0",
        ],
    );
    // A failing doStep: a ground drift so large that the position overflows in the second step.
    let overflow = [
        "run",
        plant.to_str().unwrap(),
        "--stop",
        "3",
        "--step",
        "1",
        "--out",
        o,
        "--set",
        "plant.slip_vx=1.5e308",
    ];
    let err = refused(
        &overflow,
        &[
            "plant (SpherePlant): fmi2DoStep at t = 1 failed",
            "the FMU logged",
            "non-finite",
        ],
    );
    assert!(err.contains("rows computed so far"), "{err}");
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 2, "t_0 and t_1 were written before the failure");
    // Absurd but finite inputs cost bounded time (no hang).
    ok(&[
        "run",
        plant.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.5",
        "--out",
        o,
        "--set",
        "plant.motor1_speed=1e300",
    ]);
    // A step that does not divide the interval: the last one is shortened to end at the stop.
    ok(&[
        "run",
        plant.to_str().unwrap(),
        "--stop",
        "1",
        "--step",
        "0.03",
        "--out",
        o,
    ]);
    let (_, rows) = read_csv(&out);
    let times: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(times.len(), 35);
    assert_eq!(times[33], 33.0 * 0.03);
    assert_eq!(*times.last().unwrap(), 1.0);
}

#[test]
fn fmu_messages_follow_verbosity() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v.csv");
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let args = |extra: &[&str]| {
        let mut a = extra.to_vec();
        a.extend([
            "run",
            ssp.to_str().unwrap(),
            "--stop",
            "0.1",
            "--out",
            out.to_str().unwrap(),
            "--set",
            "controller.fbeta=1",
        ]);
        cosim(&a)
    };
    let stderr = |o: Output| String::from_utf8_lossy(&o.stderr).into_owned();
    let default = stderr(args(&[]));
    assert!(
        default.contains("controller") && default.contains("fbeta = 1 <= fy = 1.5"),
        "{default}"
    );
    assert!(
        !default.contains("initialized at t = 0"),
        "info is hidden by default: {default}"
    );
    let verbose = stderr(args(&["-v"]));
    assert!(verbose.contains("initialized at t = 0"), "{verbose}");
    let quiet = stderr(args(&["-q"]));
    assert!(!quiet.contains("fbeta"), "{quiet}");
}

#[test]
fn sweep_runs_cases_in_order_and_reports_each_outcome() {
    use sphere_math::scenario::{Metrics, scenario, simulate};
    let dir = tempfile::tempdir().unwrap();
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let cases = dir.path().join("cases.csv");
    std::fs::write(
        &cases,
        "case,scenario,stop,controller.R,controller.fx,controller.fy,plant.R\n\
         paper-line,line,,,,,\n\
         bad-radius,line,,-1,,,\n\
         pushed-away,line,,,-5,-5,\n\
         short-circle,circle,30,,,,\n\
         mismatch,line,,,,,0.33\n",
    )
    .unwrap();
    let run = |jobs: &str, out: &Path| {
        ok(&[
            "sweep",
            cases.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--jobs",
            jobs,
            "--ssp",
            ssp.to_str().unwrap(),
        ])
    };
    let one = dir.path().join("one.csv");
    let two = dir.path().join("two.csv");
    let stdout = run("2", &two);
    assert!(
        stdout.contains("5 cases on 2 workers") && stdout.contains("3 ok, 1 error, 1 diverged"),
        "{stdout}"
    );
    run("1", &one);
    assert_eq!(
        std::fs::read_to_string(&one).unwrap(),
        std::fs::read_to_string(&two).unwrap(),
        "parallel = sequential"
    );
    let mut reader = csv::Reader::from_path(&two).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    assert_eq!(&header[..3], ["case", "status", "message"]);
    assert_eq!(&header[3..], Metrics::NAMES);
    let rows: Vec<Vec<String>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    let names: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(
        names,
        [
            "paper-line",
            "bad-radius",
            "pushed-away",
            "short-circle",
            "mismatch"
        ]
    );
    // The FMUs in a sweep give exactly the pure-math closed loop's metrics.
    let line = scenario("line").unwrap();
    let expected = Metrics::of(&simulate(&line, 0.01), &line.trajectory).values();
    let got: Vec<f64> = rows[0][3..].iter().map(|v| v.parse().unwrap()).collect();
    assert_eq!(rows[0][1], "ok");
    assert_eq!(got, expected);
    assert_eq!(rows[1][1], "error");
    assert!(
        rows[1][2].contains("`R` = -1 rejected: R must be > 0"),
        "{}",
        rows[1][2]
    );
    assert!(rows[1][3..].iter().all(String::is_empty));
    assert_eq!(rows[2][1], "diverged");
    assert!(rows[2][2].contains("> 10 m"), "{}", rows[2][2]);
    assert_eq!(rows[3][1], "ok");
    assert_eq!(rows[4][1], "ok", "a 10 % radius mismatch still tracks");
    // Bad tables are refused.
    std::fs::write(&cases, "case,scenario\nx,ellipse\n").unwrap();
    refused(
        &[
            "sweep",
            cases.to_str().unwrap(),
            "--out",
            one.to_str().unwrap(),
            "--ssp",
            ssp.to_str().unwrap(),
        ],
        &["unknown scenario `ellipse`"],
    );
    std::fs::write(&cases, "case,scenario,gain\nx,line,1\n").unwrap();
    refused(
        &[
            "sweep",
            cases.to_str().unwrap(),
            "--out",
            one.to_str().unwrap(),
            "--ssp",
            ssp.to_str().unwrap(),
        ],
        &["column `gain`"],
    );
}

/// Parallel workers run instances of the same names; each failure must still quote what its own
/// FMU logged (the kept lines were once keyed by instance name, and one worker's fresh instance
/// cleared another's lines between the FMU's message and the report).
#[test]
fn parallel_failures_each_quote_their_own_fmu() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let cases = dir.path().join("cases.csv");
    let mut table = String::from("case,scenario,stop,controller.R\n");
    // Many short cases: the old fault showed in about one run of three at this size.
    for i in 0..600 {
        match i % 2 {
            0 => table += &format!("bad-{},line,0.01,-{}\n", i + 1, i + 1),
            _ => table += &format!("good-{i},line,0.01,\n"),
        }
    }
    std::fs::write(&cases, table).unwrap();
    let out = dir.path().join("out.csv");
    ok(&[
        "sweep",
        cases.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--jobs",
        "8",
        "--ssp",
        ssp.to_str().unwrap(),
    ]);
    let mut reader = csv::Reader::from_path(&out).unwrap();
    let rows: Vec<Vec<String>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 600);
    for row in rows.iter().filter(|r| r[0].starts_with("bad-")) {
        let value = row[0].trim_start_matches("bad");
        assert_eq!(row[1], "error", "{row:?}");
        assert!(
            row[2].contains(&format!("`R` = {value} rejected: R must be > 0")),
            "{row:?}"
        );
        assert_eq!(
            row[2].matches("rejected").count(),
            1,
            "its own FMU only: {row:?}"
        );
    }
}

#[test]
fn tune_finds_what_brute_force_finds_and_reports_unstable_candidates() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let out = dir.path().join("tune");
    let bounds = "fx=0.8:1.6,fy=0.8:1.2,fpsi=4:4,fbeta=1:3";
    let stdout = ok(&[
        "tune",
        "line",
        "--bounds",
        bounds,
        "--grid",
        "2",
        "--iterations",
        "0",
        "--out",
        out.to_str().unwrap(),
        "--ssp",
        ssp.to_str().unwrap(),
    ]);
    assert!(
        stdout.contains("8 candidates") && stdout.contains("2 unstable"),
        "{stdout}"
    );
    let mut reader = csv::Reader::from_path(out.join("candidates.csv")).unwrap();
    let rows: Vec<Vec<String>> = reader
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 8);
    let unstable: Vec<&Vec<String>> = rows.iter().filter(|r| r[6] == "unstable").collect();
    assert_eq!(unstable.len(), 2, "fbeta = 1 <= fy = 1.2, for each fx");
    assert!(unstable[0][8].contains("fbeta = 1 <= fy = 1.2"));
    // Brute force: the same grid as a sweep table.
    let cases = dir.path().join("grid.csv");
    let mut table = String::from(
        "case,scenario,controller.fx,controller.fy,controller.fpsi,controller.fbeta\n",
    );
    for r in rows.iter().filter(|r| r[6] == "ok") {
        table.push_str(&format!(
            "{},line,{},{},{},{}\n",
            r[0], r[2], r[3], r[4], r[5]
        ));
    }
    std::fs::write(&cases, table).unwrap();
    let results = dir.path().join("grid-results.csv");
    ok(&[
        "sweep",
        cases.to_str().unwrap(),
        "--out",
        results.to_str().unwrap(),
        "--ssp",
        ssp.to_str().unwrap(),
    ]);
    let mut reader = csv::Reader::from_path(&results).unwrap();
    let brute: Vec<(String, f64)> = reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            (r[0].to_string(), r[6].parse::<f64>().unwrap())
        })
        .collect();
    for (index, mean_path_distance) in &brute {
        let row = rows.iter().find(|r| &r[0] == index).unwrap();
        assert_eq!(
            row[7].parse::<f64>().unwrap(),
            *mean_path_distance,
            "candidate {index}"
        );
    }
    let (best_index, best_value) = brute
        .iter()
        .min_by(|a, b| a.1.partial_cmp(&b.1).unwrap())
        .map(|(i, v)| (i.clone(), *v))
        .unwrap();
    let best_row = rows.iter().find(|r| r[0] == best_index).unwrap();
    let best_md = std::fs::read_to_string(out.join("best.md")).unwrap();
    assert!(best_md.contains(&format!("{best_value:.6}")), "{best_md}");
    assert!(
        best_md.contains(&format!(
            "fbeta = {:.4}",
            best_row[5].parse::<f64>().unwrap()
        )),
        "{best_md}"
    );
    // A local search after the grid never ends worse than the grid's best.
    let refined = dir.path().join("refined");
    ok(&[
        "tune",
        "line",
        "--bounds",
        bounds,
        "--grid",
        "2",
        "--iterations",
        "6",
        "--out",
        refined.to_str().unwrap(),
        "--ssp",
        ssp.to_str().unwrap(),
    ]);
    let mut reader = csv::Reader::from_path(refined.join("candidates.csv")).unwrap();
    let objectives: Vec<(String, f64)> = reader
        .records()
        .filter_map(|r| {
            let r = r.unwrap();
            r[7].parse::<f64>().ok().map(|v| (r[1].to_string(), v))
        })
        .collect();
    assert!(objectives.iter().any(|(phase, _)| phase == "local"));
    let overall = objectives
        .iter()
        .map(|(_, v)| *v)
        .fold(f64::INFINITY, f64::min);
    assert!(overall <= best_value);
    refused(
        &[
            "tune",
            "line",
            "--bounds",
            "fz=1:2",
            "--out",
            refined.to_str().unwrap(),
        ],
        &["unknown factor `fz`"],
    );
    refused(
        &[
            "tune",
            "ellipse",
            "--out",
            refined.to_str().unwrap(),
            "--ssp",
            ssp.to_str().unwrap(),
        ],
        &["unknown scenario `ellipse`"],
    );
}

#[test]
fn tune_objective_averages_seeds_and_weights_scenarios() {
    let dir = tempfile::tempdir().unwrap();
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let s = ssp.to_str().unwrap();
    let point = "fx=1:1,fy=1:1,fpsi=4:4,fbeta=3:3";
    let cases = dir.path().join("c.csv");
    std::fs::write(
        &cases,
        "case,scenario,controller.fx,controller.fy,controller.fpsi,controller.fbeta,controller.noise_seed\n\
         n1,line-noise,1,1,4,3,1\nn2,line-noise,1,1,4,3,2\nline,line,1,1,4,3,\ncircle,circle,1,1,4,3,\n",
    )
    .unwrap();
    let results = dir.path().join("r.csv");
    ok(&[
        "sweep",
        cases.to_str().unwrap(),
        "--out",
        results.to_str().unwrap(),
        "--ssp",
        s,
    ]);
    let mut reader = csv::Reader::from_path(&results).unwrap();
    let mpd: Vec<f64> = reader
        .records()
        .map(|r| r.unwrap()[6].parse().unwrap())
        .collect();
    let objective = |out: &Path| -> f64 {
        let mut r = csv::Reader::from_path(out.join("candidates.csv")).unwrap();
        let row = r.records().next().unwrap().unwrap();
        assert_eq!(&row[6], "ok");
        row[7].parse().unwrap()
    };
    let noisy = dir.path().join("noisy");
    ok(&[
        "tune",
        "line-noise",
        "--seeds",
        "2",
        "--bounds",
        point,
        "--iterations",
        "0",
        "--out",
        noisy.to_str().unwrap(),
        "--ssp",
        s,
    ]);
    assert!((objective(&noisy) - (mpd[0] + mpd[1]) / 2.0).abs() < 1e-15);
    let weighted = dir.path().join("weighted");
    ok(&[
        "tune",
        "line:1,circle:0.5",
        "--bounds",
        point,
        "--iterations",
        "0",
        "--out",
        weighted.to_str().unwrap(),
        "--ssp",
        s,
    ]);
    assert!((objective(&weighted) - (mpd[2] + 0.5 * mpd[3])).abs() < 1e-15);
}

#[test]
fn every_stop_and_step_pair_ends_exactly_at_the_stop_time() {
    // SpherePlant refuses a step past the stop time given to fmi2SetupExperiment.
    let dir = tempfile::tempdir().unwrap();
    let plant = ssd(dir.path(), &[("plant", "SpherePlant.fmu")], &[]);
    let out = dir.path().join("g.csv");
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut pairs = vec![(0.01, 0.001), (1.0, 0.3), (0.3, 0.1), (7.7, 0.7)];
    for _ in 0..12 {
        let stop = (next() * 10.0 * 1e4).round() / 1e4 + 1e-3;
        let step = stop / (1.0 + next() * 300.0);
        pairs.push((stop, step));
    }
    for (stop, step) in pairs {
        let (s, h) = (format!("{stop:?}"), format!("{step:?}"));
        ok(&[
            "run",
            plant.to_str().unwrap(),
            "--stop",
            &s,
            "--step",
            &h,
            "--out",
            out.to_str().unwrap(),
            "--record",
            "plant.x",
        ]);
        let (_, rows) = read_csv(&out);
        assert_eq!(rows.last().unwrap()[0], stop, "stop {s}, step {h}");
        assert!(
            rows.windows(2).all(|w| w[0][0] < w[1][0]),
            "stop {s}, step {h}"
        );
    }
}

#[test]
fn the_noise_study_is_reproducible_and_matches_the_paper_run() {
    use sphere_math::scenario::{Metrics, scenario, simulate};
    let dir = tempfile::tempdir().unwrap();
    let ssp = fmu_dir().join("SphereRobot.ssp");
    let run = |jobs: &str, out: &Path| {
        ok(&[
            "noise-study",
            "line",
            "--periods",
            "0.01,0.05",
            "--seeds",
            "3",
            "--jobs",
            jobs,
            "--ssp",
            ssp.to_str().unwrap(),
            "--out-dir",
            out.to_str().unwrap(),
        ])
    };
    let (one, two) = (dir.path().join("one"), dir.path().join("two"));
    let stdout = run("1", &one);
    run("2", &two);
    let csv = std::fs::read(one.join("noise_study.csv")).unwrap();
    assert_eq!(
        csv,
        std::fs::read(two.join("noise_study.csv")).unwrap(),
        "1 and 2 workers"
    );
    assert!(one.join("noise_study.png").exists() && one.join("noise_study.md").exists());
    assert!(
        stdout.contains("| 0.01 |") && stdout.contains("slope"),
        "{stdout}"
    );
    let text = String::from_utf8(csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("scenario,h,seed,steady_max_position_error,steady_rms_position_error")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2 * 3);
    let seed1 = rows.iter().find(|r| r[1] == "0.01" && r[2] == "1").unwrap();
    // The paper's line-noise run (sigma 0.1, seed 1, h 0.01): the pure-math closed loop's number.
    let line_noise = scenario("line-noise").unwrap();
    let expected = Metrics::of(&simulate(&line_noise, 0.01), &line_noise.trajectory);
    assert_eq!(
        seed1[3].parse::<f64>().unwrap(),
        expected.steady_max_position_error
    );
    assert!((expected.steady_max_position_error - 0.047678).abs() < 5e-7);
    // Other seeds give other numbers.
    let seed2 = rows.iter().find(|r| r[1] == "0.01" && r[2] == "2").unwrap();
    assert_ne!(seed1[3], seed2[3]);
}
