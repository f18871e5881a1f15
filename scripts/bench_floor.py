#!/usr/bin/env python3
"""cosim against the C floor, FMI 2.0 and FMI 3.0 side by side: the circle loop of
target/fmu/SphereRobot.ssp (FMI 2.0) and target/fmu/fmi3/SphereRobot.ssp (FMI 3.0) stepped, in one
run, round robin, each pinned to CPU 0: `cosim run` on our FMUs; cosim/benches/c_loop.c (a C master
making the same calls and nothing else) on our FMUs; the same C loop on C FMUs of the same model
(cosim/benches/c_fmus/, built for either version), the floor; and the C loop with one C FMU swapped
in at a time. Then callgrind instructions per coupled step of each. The C loop times the importer
apart from the exporter: cosim / C loop is what cosim's calls cost, C loop on ours / the floor what
our FMUs' front end costs, in each version. Checks first that the C loop ends on cosim's values bit
for bit, and the C FMUs on ours to 1e-9. Prints a Markdown section.

Usage: python3 scripts/bench_floor.py [--rounds 5] [--steps 3000000] [--h 0.001] [--fmi 2 3]
(after `cargo run --release -p build-tools -- package` and `cargo build --release -p experiments`)."""
import argparse
import os
import pathlib
import re
import statistics
import subprocess
import tempfile
import xml.etree.ElementTree as ET
import zipfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
COSIM = pathlib.Path(os.environ.get("COSIM_BINARY") or ROOT / "target" / "release" / "cosim")
SSPS = {2: ROOT / "target/fmu/SphereRobot.ssp", 3: ROOT / "target/fmu/fmi3/SphereRobot.ssp"}
LOOP_SOURCE = ROOT / "cosim/benches/c_loop.c"
LOOP = ROOT / "target/bench/c_loop"
C_FMUS = {"plant": "plant", "controller": "controller"}
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"


def c_fmu(instance: str, version: int) -> pathlib.Path:
    return LOOP.parent / f"{instance}_c{version}.so"


def describe(folder: pathlib.Path) -> tuple[int, str, str, dict[str, int]]:
    """(FMI version, model identifier, GUID or instantiation token, value references by name)."""
    md = ET.parse(folder / "modelDescription.xml").getroot()
    identifier = md.find("CoSimulation").get("modelIdentifier")
    if md.get("fmiVersion", "").startswith("3"):
        variables = {v.get("name"): int(v.get("valueReference")) for v in md.find("ModelVariables")}
        return 3, identifier, md.get("instantiationToken"), variables
    return 2, identifier, md.get("guid"), {v.get("name"): int(v.get("valueReference"))
                                           for v in md.iter("ScalarVariable")}


def plan(ssp: pathlib.Path, work: pathlib.Path) -> tuple[pathlib.Path, list[str]]:
    """The SSP as a c_loop plan (FMUs in cosim's stage order), and the connected outputs' names."""
    with zipfile.ZipFile(ssp) as z:
        z.extractall(work)
    ssd = ET.parse(work / "SystemStructure.ssd").getroot()
    order = re.search(r"order: ([^)]+)\)", run_cosim(ssp, ["--stop", "0.01", "--step", "0.01"])).group(1).split(", ")
    components, variables, lines = {}, {}, []
    for c in ssd.iter(SSD + "Component"):
        name = c.get("name")
        folder = work / name
        with zipfile.ZipFile(work / c.get("source")) as z:
            z.extractall(folder)
        version, identifier, token, variables[name] = describe(folder)
        # FMI 2.0 takes the resources as a URI, FMI 3.0 as a path ending in a separator.
        resources = f"file://{folder / 'resources'}" if version == 2 else f"{folder / 'resources'}/"
        kind, platform = ("fmu", "linux64") if version == 2 else ("fmu3", "x86_64-linux")
        line = f"{kind} {name} {folder / 'binaries' / platform / f'{identifier}.so'} {token} {resources}"
        starts = [f"{ty.lower()} {name} {variables[name][p.get('name')]} {value.get('value')}"
                  for p in c.iter(SSV + "Parameter") for ty in ("Real", "Integer")
                  if (value := p.find(SSV + ty)) is not None]
        components[name] = (line, starts)
    for name in order:
        line, starts = components[name]
        lines.append(line)
        lines += starts
    outputs = []
    # Links grouped by the consumer's stage, as cosim sets each FMU's inputs in one call.
    for name in order:
        for k in ssd.iter(SSD + "Connection"):
            a, av, b, bv = (k.get(x) for x in ("startElement", "startConnector", "endElement", "endConnector"))
            if b == name:
                lines.append(f"link {a} {variables[a][av]} {b} {variables[b][bv]}")
                outputs.append(f"{a}.{av}")
    path = work / "plan.txt"
    path.write_text("\n".join(lines) + "\n")
    return path, outputs


def with_c_fmus(plan_file: pathlib.Path, instances: set[str], name: str) -> pathlib.Path:
    """`plan_file` with the C FMU's library (of the FMU's version) for each of `instances`."""
    out = plan_file.with_name(f"{name}.txt")
    out.write_text("".join(
        f"{w[0]} {w[1]} {c_fmu(w[1], 3 if w[0] == 'fmu3' else 2)} {w[3]} {w[4]}\n"
        if (w := line.split())[0] in ("fmu", "fmu3") and w[1] in instances else line + "\n"
        for line in plan_file.read_text().splitlines()))
    return out


def run_cosim(ssp: pathlib.Path, args: list[str]) -> str:
    return subprocess.run([str(COSIM), "run", str(ssp), *args], check=True, capture_output=True, text=True).stdout


def run_loop(plan_file: pathlib.Path, steps: int, h: float) -> str:
    return subprocess.run([str(LOOP), str(plan_file), str(steps), repr(h)], check=True, capture_output=True,
                          text=True).stdout


def ns(text: str) -> float:
    return float(re.search(r"([0-9.]+) ns per step", text).group(1))


def instructions(command: list[str]) -> int:
    with tempfile.NamedTemporaryFile() as out:
        done = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={out.name}", *command],
                              capture_output=True, text=True, check=True)
    return int(re.search(r"Collected : (\d+)", done.stderr).group(1))


def check(version: int, plan_file: pathlib.Path, outputs: list[str], floor_plan: pathlib.Path, work: pathlib.Path
          ) -> float:
    """The same calls give the same numbers: the C loop's last values against cosim's last row, bit
    for bit; and how far the C FMUs end from ours."""
    stop = 30000 * 0.01
    last = run_loop(plan_file, 30000, 0.01).splitlines()[1:]
    csv = work / f"cosim{version}.csv"
    run_cosim(SSPS[version], ["--stop", str(stop), "--step", "0.01", "--record", ",".join(outputs), "--out", str(csv)])
    header, *rows = csv.read_text().splitlines()
    row = dict(zip(header.split(","), rows[-1].split(",")))
    values = [float(line.split()[2]) for line in last]
    theirs = [float(row[o]) for o in dict.fromkeys(outputs)]
    assert sorted(values) == sorted(theirs), (version, values, theirs)
    floor = [float(line.split()[2]) for line in run_loop(floor_plan, 30000, 0.01).splitlines()[1:]]
    worst = max(abs(x - y) for x, y in zip(values, floor))
    assert worst < 1e-9, (version, values, floor)
    return worst


def build() -> None:
    LOOP.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["gcc", "-O2", "-o", str(LOOP), str(LOOP_SOURCE), "-ldl"], check=True)
    for instance, source in C_FMUS.items():
        for version, flags in ((2, []), (3, ["-DFLOOR_FMI3"])):
            subprocess.run(["gcc", "-O3", *flags, "-shared", "-fPIC", "-o", str(c_fmu(instance, version)),
                            str(ROOT / "cosim/benches/c_fmus" / f"{source}.c"), "-lm"], check=True)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=5)
    # Runs of about half a second each: shorter ones (0.06 s) swung by 50 % between rounds.
    parser.add_argument("--steps", type=int, default=3_000_000)
    parser.add_argument("--h", type=float, default=0.001)
    parser.add_argument("--fmi", type=int, nargs="+", choices=(2, 3), default=[2, 3])
    parser.add_argument("--check-only", action="store_true", help="the agreement checks alone (tests/test_floor.py)")
    a = parser.parse_args()
    build()
    commands, worst = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for version in a.fmi:
            work = pathlib.Path(tmp) / f"fmi{version}"
            work.mkdir()
            plan_file, outputs = plan(SSPS[version], work)
            # The floor: the same plan with the C FMUs' libraries; and with one of them swapped in at a
            # time, to see which FMU carries a difference.
            floor_plan = with_c_fmus(plan_file, set(C_FMUS), "floor")
            swapped = {instance: with_c_fmus(plan_file, {instance}, f"c_{instance}") for instance in C_FMUS}
            worst[version] = check(version, plan_file, outputs, floor_plan, work)
            # Each loop as the command that runs `n` steps of h and prints its ns per step.
            ssp = SSPS[version]
            commands[version, "cosim"] = lambda n, ssp=ssp: [str(COSIM), "run", str(ssp), "--stop", repr(n * a.h),
                                                             "--step", repr(a.h)]
            for key, loop_plan in (("C loop", plan_file), ("floor", floor_plan),
                                   *((f"C {i}", swapped[i]) for i in C_FMUS)):
                commands[version, key] = lambda n, f=loop_plan: [str(LOOP), str(f), str(n), repr(a.h)]
        if a.check_only:
            for version, w in worst.items():
                print(f"FMI {version}.0: the C loop ends on cosim's values bit for bit; the C FMUs end {w:.1e} "
                      "from ours")
            return
        pin = ["taskset", "-c", "0"]
        timings = {key: [] for key in commands}
        for _ in range(a.rounds):
            for key, command in commands.items():
                out = subprocess.run(pin + command(a.steps), check=True, capture_output=True, text=True).stdout
                timings[key].append(ns(out))
        # Instructions per step: the difference of two run lengths, so that loading cancels.
        short, long = 10_000, 20_000
        per_step = {key: (instructions(command(long)) - instructions(command(short))) / (long - short)
                    for key, command in commands.items()}
    median = {key: statistics.median(runs) for key, runs in timings.items()}
    print(f"circle loop, h = {a.h} s, {a.steps} steps, {a.rounds} rounds round robin, each pinned to CPU 0; the C "
          "loop on our FMUs ends on cosim's values bit for bit, on the C FMUs within "
          f"{max(worst.values()):.1e}.\n")
    print("| FMI | master, FMUs | median [ns/step] | runs [ns/step] | instructions per step (callgrind) |")
    print("|---|---|---:|---|---:|")
    names = {"cosim": "cosim, ours", "C loop": "C loop, ours", "floor": "C loop, C FMUs (the floor)",
             "C plant": "C loop, C plant, our controller", "C controller": "C loop, C controller, our plant"}
    for (version, key), runs in timings.items():
        print(f"| {version}.0 | {names[key]} | {median[version, key]:.0f} | {', '.join(f'{x:.0f}' for x in runs)} "
              f"| {per_step[version, key]:.0f} |")
    m, i = median, per_step
    print("\n| FMI | ratio | time | instructions | goal |\n|---|---|---:|---:|---:|")
    for v in a.fmi:
        print(f"| {v}.0 | cosim / floor | {m[v, 'cosim'] / m[v, 'floor']:.3f} | "
              f"{i[v, 'cosim'] / i[v, 'floor']:.3f} | 1.15 |")
        print(f"| {v}.0 | our FMUs / C FMUs (both through the C loop) | {m[v, 'C loop'] / m[v, 'floor']:.3f} | "
              f"{i[v, 'C loop'] / i[v, 'floor']:.3f} | 1.05 |")
        print(f"| {v}.0 | cosim / C loop (both on our FMUs) | {m[v, 'cosim'] / m[v, 'C loop']:.3f} | "
              f"{i[v, 'cosim'] / i[v, 'C loop']:.3f} | 1.08 |")
    if set(a.fmi) == {2, 3}:
        # FMI 3.0 against FMI 2.0: the whole loop, our FMUs under the same C master (the exporter),
        # the C master on C FMUs (what the standard's calls cost), cosim over the C loop (the importer).
        print("\n| FMI 3.0 / FMI 2.0 | time | instructions | goal |\n|---|---:|---:|---:|")
        for key, what, goal in (("cosim", "cosim on our FMUs (the whole loop)", "1.03"),
                                ("C loop", "the C loop on our FMUs (the exporter)", ""),
                                ("floor", "the C loop on C FMUs (the standard's calls)", "")):
            print(f"| {what} | {m[3, key] / m[2, key]:.3f} | {i[3, key] / i[2, key]:.3f} | {goal} |")
        importer = (m[3, "cosim"] / m[3, "C loop"]) / (m[2, "cosim"] / m[2, "C loop"])
        importer_i = (i[3, "cosim"] / i[3, "C loop"]) / (i[2, "cosim"] / i[2, "C loop"])
        print(f"| cosim / C loop, 3.0 over 2.0 (the importer) | {importer:.3f} | {importer_i:.3f} | |")


if __name__ == "__main__":
    main()
