#!/usr/bin/env python3
"""cosim against the C floor: the circle loop of target/fmu/SphereRobot.ssp stepped three ways, in one
run, round robin, each pinned to CPU 0: `cosim run` on our FMUs; cosim/benches/c_loop.c (a C master
making the same calls and nothing else) on our FMUs; the same C loop on C FMUs of the same model
(cosim/benches/c_fmus/), the floor; and the C loop with one C FMU swapped in at a time. Then callgrind instructions per coupled step of each. Checks
first that the C loop ends on cosim's values bit for bit, and the C FMUs on ours to 1e-9. Prints a
Markdown section.

Usage: python3 scripts/bench_floor.py [--rounds 5] [--steps 3000000] [--h 0.001]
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
SSP = ROOT / "target/fmu/SphereRobot.ssp"
LOOP_SOURCE = ROOT / "cosim/benches/c_loop.c"
LOOP = ROOT / "target/bench/c_loop"
C_FMUS = {"plant": "plant", "controller": "controller"}
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"


def plan(work: pathlib.Path) -> tuple[pathlib.Path, list[str]]:
    """The SSP as a c_loop plan (FMUs in cosim's stage order), and the connected outputs' names."""
    with zipfile.ZipFile(SSP) as z:
        z.extractall(work)
    ssd = ET.parse(work / "SystemStructure.ssd").getroot()
    order = re.search(r"order: ([^)]+)\)", run_cosim(["--stop", "0.01", "--step", "0.01"])).group(1).split(", ")
    components, variables, lines = {}, {}, []
    for c in ssd.iter(SSD + "Component"):
        name = c.get("name")
        folder = work / name
        with zipfile.ZipFile(work / c.get("source")) as z:
            z.extractall(folder)
        md = ET.parse(folder / "modelDescription.xml").getroot()
        identifier = md.find("CoSimulation").get("modelIdentifier")
        components[name] = (folder / "binaries/linux64" / f"{identifier}.so", md.get("guid"), folder / "resources")
        variables[name] = {v.get("name"): int(v.get("valueReference")) for v in md.iter("ScalarVariable")}
        starts = []
        for p in c.iter(SSV + "Parameter"):
            for kind in ("Real", "Integer"):
                value = p.find(SSV + kind)
                if value is not None:
                    starts.append(f"{kind.lower()} {name} {variables[name][p.get('name')]} {value.get('value')}")
        components[name] += (starts,)
    for name in order:
        library, guid, resources, starts = components[name]
        lines.append(f"fmu {name} {library} {guid} file://{resources}")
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
    """`plan_file` with the C FMU's library for each of `instances`."""
    out = plan_file.with_name(f"{name}.txt")
    out.write_text("".join(
        f"fmu {w[1]} {LOOP.parent / (w[1] + '_c.so')} {w[3]} {w[4]}\n"
        if (w := line.split())[0] == "fmu" and w[1] in instances else line + "\n"
        for line in plan_file.read_text().splitlines()))
    return out


def run_cosim(args: list[str]) -> str:
    return subprocess.run([str(COSIM), "run", str(SSP), *args], check=True, capture_output=True, text=True).stdout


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


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rounds", type=int, default=5)
    # Runs of about half a second each: shorter ones (0.06 s) swung by 50 % between rounds.
    parser.add_argument("--steps", type=int, default=3_000_000)
    parser.add_argument("--h", type=float, default=0.001)
    parser.add_argument("--check-only", action="store_true", help="the agreement checks alone (tests/test_floor.py)")
    a = parser.parse_args()
    LOOP.parent.mkdir(parents=True, exist_ok=True)
    subprocess.run(["gcc", "-O2", "-o", str(LOOP), str(LOOP_SOURCE), "-ldl"], check=True)
    for instance, source in C_FMUS.items():
        subprocess.run(["gcc", "-O3", "-shared", "-fPIC", "-o", str(LOOP.parent / f"{instance}_c.so"),
                        str(ROOT / "cosim/benches/c_fmus" / f"{source}.c"), "-lm"], check=True)
    with tempfile.TemporaryDirectory() as tmp:
        plan_file, outputs = plan(pathlib.Path(tmp))
        # The floor: the same plan with the C FMUs' libraries; and with one of them swapped in at a time,
        # to see which FMU carries a difference.
        floor_plan = with_c_fmus(plan_file, set(C_FMUS), "floor")
        swapped = {instance: with_c_fmus(plan_file, {instance}, f"c_{instance}") for instance in C_FMUS}
        # The same calls give the same numbers: the C loop's last values against cosim's last row.
        stop = 30000 * 0.01
        last = run_loop(plan_file, 30000, 0.01).splitlines()[1:]
        csv = pathlib.Path(tmp) / "cosim.csv"
        run_cosim(["--stop", str(stop), "--step", "0.01", "--record", ",".join(outputs), "--out", str(csv)])
        header, *rows = csv.read_text().splitlines()
        row = dict(zip(header.split(","), rows[-1].split(",")))
        values = [float(l.split()[2]) for l in last]
        theirs = [float(row[o]) for o in dict.fromkeys(o for o in outputs)]
        assert sorted(values) == sorted(theirs), (values, theirs)
        floor = [float(l.split()[2]) for l in run_loop(floor_plan, 30000, 0.01).splitlines()[1:]]
        worst = max(abs(x - y) for x, y in zip(values, floor))
        assert worst < 1e-9, (values, floor)
        if a.check_only:
            print(f"the C loop ends on cosim's values bit for bit; the C FMUs end {worst:.1e} from ours")
            return
        # Each loop as the command that runs `n` steps of h and prints its ns per step.
        commands = {
            "cosim": lambda n: [str(COSIM), "run", str(SSP), "--stop", repr(n * a.h), "--step", repr(a.h)],
            "C loop": lambda n: [str(LOOP), str(plan_file), str(n), repr(a.h)],
            "floor": lambda n: [str(LOOP), str(floor_plan), str(n), repr(a.h)],
            **{f"C {instance}": (lambda n, f=swapped[instance]: [str(LOOP), str(f), str(n), repr(a.h)])
               for instance in C_FMUS},
        }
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
    cosim_ns, loop_ns, floor_ns = timings["cosim"], timings["C loop"], timings["floor"]
    c, l, f = (statistics.median(x) for x in (cosim_ns, loop_ns, floor_ns))
    print(f"circle loop, h = {a.h} s, {a.steps} steps, {a.rounds} rounds round robin, each pinned to CPU 0; the C "
          f"loop on our FMUs ends on cosim's values bit for bit, on the C FMUs within {worst:.1e}.\n")
    print("| master, FMUs | median [ns/step] | runs [ns/step] | instructions per step (callgrind) |")
    print("|---|---:|---|---:|")
    rows = [("cosim, ours", c, cosim_ns, "cosim"), ("C loop, ours", l, loop_ns, "C loop"),
            ("C loop, C FMUs (the floor)", f, floor_ns, "floor")]
    rows += [(f"C loop, C {i}, our {other}", statistics.median(timings[f"C {i}"]), timings[f"C {i}"], f"C {i}")
             for i, other in (("plant", "controller"), ("controller", "plant"))]
    for name, median, runs, key in rows:
        print(f"| {name} | {median:.0f} | {', '.join(f'{x:.0f}' for x in runs)} | {per_step[key]:.0f} |")
    i = per_step
    print(f"\n| ratio | time | instructions | goal |\n|---|---:|---:|---:|")
    print(f"| cosim / floor | {c / f:.3f} | {i['cosim'] / i['floor']:.3f} | 1.15 |")
    print(f"| our FMUs / C FMUs (both through the C loop) | {l / f:.3f} | {i['C loop'] / i['floor']:.3f} | 1.05 |")
    print(f"| cosim / C loop (both on our FMUs) | {c / l:.3f} | {i['cosim'] / i['C loop']:.3f} | 1.08 |")


if __name__ == "__main__":
    main()
