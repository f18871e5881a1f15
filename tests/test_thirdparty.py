"""cosim on FMUs other tools exported (found as tests/thirdparty_data.py says), against a hand-written FMPy FMU2Slave
loop in the same order (bit for bit), and its Jacobi mode against libcosim (an execution built
through its API). The loop follows cosim's documented initialization order: instantiate,
fmi2SetupExperiment, start values, fmi2EnterInitializationMode, the connected values exchanged,
fmi2ExitInitializationMode; then at each communication point exchange, record, step; the last
point is the stop time exactly."""
import csv
import pathlib
import subprocess

import numpy as np
import pytest
import sphere_cosim
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from made_fmus import with_description
from thirdparty_data import thirdparty


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def grid(stop, h):
    """cosim's communication points: t_k = k h, the last one the stop time, the last step shortened."""
    n = round(stop / h)
    if abs(n * h - stop) > 1e-9 * max(stop, h):
        n = int(stop // h) + 1
    times = [k * h for k in range(n)] + [stop]
    steps = [h] * (n - 1) + [h if times[n - 1] + h == stop else stop - times[n - 1]]
    return times, steps


SSD_HEAD = ('<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
            'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="T">'
            '<ssd:System name="T"><ssd:Elements>')


def ssd_value(value):
    if isinstance(value, bool):
        return "Boolean", "true" if value else "false"
    if isinstance(value, int):
        return "Integer", str(value)
    if isinstance(value, float):
        return "Real", repr(value)
    return "String", value


def write_ssd(path, components, connections):
    """components: [(name, fmu, {var: value})]; connections: [(a, out, b, in)]."""
    s = SSD_HEAD
    for name, fmu, starts in components:
        s += f'<ssd:Component name="{name}" source="{fmu}">'
        if starts:
            s += ('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                  '<ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>')
            for var, value in starts.items():
                ty, text = ssd_value(value)
                s += f'<ssv:Parameter name="{var}"><ssv:{ty} value="{text}"/></ssv:Parameter>'
            s += '</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>'
        s += '</ssd:Component>'
    s += '</ssd:Elements><ssd:Connections>'
    for a, av, b, bv in connections:
        s += f'<ssd:Connection startElement="{a}" startConnector="{av}" endElement="{b}" endConnector="{bv}"/>'
    s += '</ssd:Connections></ssd:System></ssd:SystemStructureDescription>'
    path.write_text(s)
    return path


class Fmu:
    """One FMU2Slave or FMU3Slave (by the FMU's fmiVersion) with typed access by variable name."""

    def __init__(self, path, name, tmp_path):
        self.md = read_model_description(path)
        self.fmi3 = self.md.fmiVersion.startswith("3.")
        self.vars = {v.name: v for v in self.md.modelVariables}
        unzipped = extract(path, unzipdir=str(tmp_path / name))
        if self.fmi3:
            self.slave = FMU3Slave(guid=self.md.instantiationToken, unzipDirectory=unzipped,
                                   modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        else:
            self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipped,
                                   modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.slave.instantiate()

    def get(self, name):
        v = self.vars[name]
        vr = [v.valueReference]
        if self.fmi3:
            if v.type == "Enumeration":
                return self.slave.getInt64(vr)[0]
            if v.type == "Float32":
                return float(self.slave.getFloat32(vr)[0])
            value = getattr(self.slave, f"get{v.type}")(vr)[0]
            return value.decode() if isinstance(value, bytes) else value
        if v.type == "Real":
            return self.slave.getReal(vr)[0]
        if v.type in ("Integer", "Enumeration"):
            return self.slave.getInteger(vr)[0]
        if v.type == "Boolean":
            return bool(self.slave.getBoolean(vr)[0])
        return self.slave.getString(vr)[0].decode()

    def set(self, name, value):
        v = self.vars[name]
        vr = [v.valueReference]
        if self.fmi3:
            kind = {"Enumeration": "Int64"}.get(v.type, v.type)
            cast = {"Float32": float, "Float64": float, "Boolean": bool, "String": str}.get(kind, int)
            getattr(self.slave, f"set{kind}")(vr, [cast(value)])
        elif v.type == "Real":
            self.slave.setReal(vr, [float(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.slave.setInteger(vr, [int(value)])
        elif v.type == "Boolean":
            self.slave.setBoolean(vr, [bool(value)])
        else:
            self.slave.setString(vr, [value])

    def setup(self, stop):
        """FMI 2.0: fmi2SetupExperiment; FMI 3.0 takes the experiment at initialization."""
        if not self.fmi3:
            self.slave.setupExperiment(startTime=0.0, stopTime=stop)
        self.stop = stop

    def enter_initialization(self):
        if self.fmi3:
            self.slave.enterInitializationMode(startTime=0.0, stopTime=self.stop)
        else:
            self.slave.enterInitializationMode()

    def do_step(self, t, h):
        self.slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)


def fmpy_loop(tmp_path, components, connections, stages, record, stop, h):
    """stages: lists of instance names in cosim's order; a list of two or more is a loop, whose
    members are read once at the start (the first guess), then set and read twice at every point
    (cosim's second pass, which finds nothing changed)."""
    fmus = {name: Fmu(fmu, name, tmp_path) for name, fmu, _ in components}
    values = {}
    seeded = []

    def exchange():
        done = set()
        for stage in stages:
            if len(stage) > 1 and not seeded:
                # A loop's first guess: the members' own outputs.
                for a, av, _, _ in connections:
                    if a in stage:
                        values[(a, av)] = fmus[a].get(av)
                seeded.append(True)
            for _ in range(2 if len(stage) > 1 else 1):
                for name in stage:
                    for a, av, b, bv in connections:
                        if b == name and (a in done or a in stage):
                            fmus[b].set(bv, values[(a, av)])
                    for a, av, _, _ in connections:
                        if a == name:
                            values[(a, av)] = fmus[a].get(av)
            done.update(stage)
        for a, av, b, bv in connections:
            if a not in done:
                continue
            if stages_index(stages, a) > stages_index(stages, b):
                fmus[b].set(bv, values[(a, av)])

    for name, _, starts in components:
        fmus[name].setup(stop)
        for var, value in starts.items():
            fmus[name].set(var, value)
        fmus[name].enter_initialization()
    exchange()
    for f in fmus.values():
        f.slave.exitInitializationMode()
    times, steps = grid(stop, h)
    rows = []
    for k, t in enumerate(times):
        exchange()
        rows.append([t] + [fmus[i].get(v) for i, v in (r.split(".", 1) for r in record)])
        if k < len(steps):
            for f in fmus.values():
                f.do_step(t, steps[k])
    for f in fmus.values():
        f.slave.terminate()
        f.slave.freeInstance()
    return rows


def stages_index(stages, name):
    return next(i for i, s in enumerate(stages) if name in s)


def as_text(v):
    if isinstance(v, bool):
        return "1" if v else "0"
    return v


def assert_same(cosim_rows, python_rows):
    assert len(cosim_rows) == len(python_rows)
    for k, (c, p) in enumerate(zip(cosim_rows, python_rows)):
        assert float(c[0]) == p[0], f"time of row {k}"
        for a, b in zip(c[1:], p[1:]):
            b = as_text(b)
            if isinstance(b, str):
                assert a == b, f"row {k}: {a!r} != {b!r}"
            else:
                assert float(a) == b, f"row {k}: {a} != {b}"


def csv_text(value):
    """A value of the package's result as cosim's CSV writes it."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def run_cli(cosim, ssd, out, stop, h, record, *extra):
    """`cosim run` itself, where the test is of what its CSV holds (hex, digits)."""
    subprocess.run([cosim, "-q", "run", str(ssd), "--stop", repr(stop), "--step", repr(h), "--out", str(out),
                    "--record", ",".join(record), *extra], check=True, stdout=subprocess.DEVNULL)
    return read_csv(out)


def run_cosim(ssd, stop, h, record, **settings):
    """The run through the Python package (its numbers are `cosim run`'s bit for bit:
    test_python.py), as the CSV's header and text rows."""
    result = sphere_cosim.simulate(ssd, stop_time=stop, step_size=h, output=record, **settings)
    return list(result.dtype.names), [[csv_text(v) for v in row] for row in result.tolist()]


FEEDTHROUGH_TYPES = [
    ("Float64_continuous_output", "Float64_continuous_input"),
    ("Float64_discrete_output", "Float64_discrete_input"),
    ("Int32_output", "Int32_input"),
    ("Boolean_output", "Boolean_input"),
    ("String_output", "String_input"),
    ("Enumeration_output", "Enumeration_input"),
]


def test_feedthrough_chain_of_every_type_equals_an_fmpy_loop(cosim, tmp_path):
    ft = thirdparty("reference-fmus/Feedthrough.fmu")
    starts = {"Float64_continuous_input": 0.1, "Float64_discrete_input": -3.5, "Int32_input": 12,
              "Boolean_input": True, "String_input": "via every FMU", "Enumeration_input": 2,
              "Float64_fixed_parameter": 4.25}
    components = [("a", ft, starts), ("b", ft, {}), ("c", ft, {})]
    connections = [(x, o, y, i) for x, y in (("a", "b"), ("b", "c")) for o, i in FEEDTHROUGH_TYPES]
    record = [f"{n}.{o}" for n in ("b", "c") for o, _ in FEEDTHROUGH_TYPES] + ["a.Float64_fixed_parameter"]
    ssd = write_ssd(tmp_path / "chain.ssd", components, connections)
    header, rows = run_cosim(ssd, 1.0, 0.1, record)
    assert header == ["time"] + record
    python = fmpy_loop(tmp_path, components, connections, [["a"], ["b"], ["c"]], record, 1.0, 0.1)
    assert_same(rows, python)
    assert rows[-1][record.index("c.String_output") + 1] == "via every FMU"


@pytest.mark.parametrize("name,stop,h,record", [
    ("Dahlquist", 10.0, 0.1, ["m.x", "m.k"]),
    ("VanDerPol", 20.0, 0.01, ["m.x0", "m.x1", "m.mu"]),
    ("BouncingBall", 3.0, 0.01, ["m.h", "m.v"]),
    ("Stair", 8.8, 0.2, ["m.counter"]),
    ("Dahlquist", 1.0, 0.3, ["m.x"]),  # a step that does not divide the interval
])
def test_reference_fmus_equal_an_fmpy_loop(cosim, tmp_path, name, stop, h, record):
    components = [("m", thirdparty(f"reference-fmus/{name}.fmu"), {})]
    ssd = write_ssd(tmp_path / f"{name}.ssd", components, [])
    _, rows = run_cosim(ssd, stop, h, record)
    assert_same(rows, fmpy_loop(tmp_path, components, [], [["m"]], record, stop, h))


TRUCK_RECORD = ["chassis.position", "chassis.velocity", "wheel.position", "wheel.out_spring_damper_f",
                "chassis.solverType", "wheel.mass"]


def truck(tmp_path):
    components = [
        ("chassis", thirdparty("osp-quarter-truck/Chassis.fmu"), {"mass": 400.0, "solverType": "Euler", "timeStep": 1e-5}),
        ("wheel", thirdparty("osp-quarter-truck/Wheel.fmu"), {"mass": 40.0, "solverType": "Euler", "timeStep": 1e-5}),
    ]
    connections = [("chassis", "velocity", "wheel", "in_vel"), ("wheel", "out_spring_damper_f", "chassis", "force")]
    return components, connections, write_ssd(tmp_path / "truck.ssd", components, connections)


def test_quarter_truck_with_its_osp_configuration_equals_an_fmpy_loop(cosim, tmp_path):
    components, connections, ssd = truck(tmp_path)
    _, rows = run_cosim(ssd, 0.2, 1e-4, TRUCK_RECORD, strict=True)
    python = fmpy_loop(tmp_path, components, connections, [["chassis", "wheel"]], TRUCK_RECORD, 0.2, 1e-4)
    assert_same(rows, python)
    assert {r[5] for r in rows} == {"Euler"} and {r[6] for r in rows} == {"40.0"}
    # The wheel pushes the chassis up: the run really couples the two.
    assert abs(float(rows[-1][1])) > 1e-3


# ---- libcosim: Jacobi -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def quiet_libcosim():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.WARNING)


def connect_integers(execution, a, va, b, vb):
    """libcosimpy 0.0.6's connect_integer_variables calls a wrapper under another name; call that."""
    return execution._CosimExecution__connect_int_variables(execution._CosimExecution__ptr, a, va, b, vb)


def libcosim_execution(components, connections, h):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave
    execution = CosimExecution.from_step_size(step_size=round(h * 1e9))
    index, refs = {}, {}
    for name, path, starts in components:
        index[name] = execution.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name=name))
        refs[name] = {v.name: v for v in read_model_description(path).modelVariables}
        for var, value in starts.items():
            v = refs[name][var]
            setter = {"Real": execution.real_initial_value, "Integer": execution.integer_initial_value,
                      "Enumeration": execution.integer_initial_value, "Boolean": execution.boolean_initial_value,
                      "String": execution.string_initial_value}[v.type]
            setter(index[name], v.valueReference, value)
    for a, av, b, bv in connections:
        ty = refs[a][av].type
        if ty in ("Integer", "Enumeration"):
            connect = lambda *args: connect_integers(execution, *args)  # noqa: E731
        else:
            connect = {"Real": execution.connect_real_variables, "Boolean": execution.connect_boolean_variables,
                       "String": execution.connect_string_variables}[ty]
        assert connect(index[a], refs[a][av].valueReference, index[b], refs[b][bv].valueReference) == 0
    return execution, index, refs


def libcosim_samples(execution, index, refs, record, times):
    from libcosimpy.CosimObserver import CosimObserver
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer)
    samples = []
    for t in times:
        assert execution.simulate_until(target_time=round(t * 1e9))
        row = []
        for r in record:
            i, v = r.split(".", 1)
            var = refs[i][v]
            if var.type == "Real":
                row.append(observer.last_real_values(index[i], [var.valueReference])[0])
            elif var.type in ("Integer", "Enumeration"):
                row.append(observer.last_integer_values(index[i], [var.valueReference])[0])
            elif var.type == "Boolean":
                row.append(observer.last_boolean_values(index[i], [var.valueReference])[0])
            else:
                row.append(observer.last_string_values(index[i], [var.valueReference])[0])
        samples.append(row)
    return samples


def assert_close_to_libcosim(rows, samples, record, times, h):
    worst = 0.0
    for t, sample in zip(times, samples):
        row = rows[round(t / h)]
        assert float(row[0]) == pytest.approx(t)
        for name, ours, theirs in zip(record, row[1:], sample):
            if isinstance(theirs, (bytes, str)):
                assert ours == (theirs.decode() if isinstance(theirs, bytes) else theirs), name
            elif isinstance(theirs, bool):
                assert ours == ("1" if theirs else "0"), name
            else:
                worst = max(worst, abs(float(ours) - theirs) / max(1.0, abs(theirs)))
    print("max relative |libcosim - cosim --jacobi|", worst)
    assert worst <= 1e-12


def test_quarter_truck_jacobi_equals_libcosim(cosim, tmp_path, quiet_libcosim):
    components, connections, ssd = truck(tmp_path)
    record = TRUCK_RECORD[:4]
    _, rows = run_cosim(ssd, 0.2, 1e-4, record, jacobi=True)
    execution, index, refs = libcosim_execution(components, connections, 1e-4)
    times = [0.01 * k for k in range(1, 21)]
    assert_close_to_libcosim(rows, libcosim_samples(execution, index, refs, record, times), record, times, 1e-4)


def test_feedthrough_chain_jacobi_equals_libcosim(cosim, tmp_path, quiet_libcosim):
    ft = thirdparty("reference-fmus/Feedthrough.fmu")
    components = [("a", ft, {"Float64_continuous_input": 0.75, "Int32_input": 3, "Boolean_input": True,
                             "String_input": "s"}), ("b", ft, {}), ("c", ft, {})]
    connections = [(x, o, y, i) for x, y in (("a", "b"), ("b", "c")) for o, i in FEEDTHROUGH_TYPES
                   if not o.startswith("Enumeration")]
    record = [f"c.{o}" for o, _ in FEEDTHROUGH_TYPES if not o.startswith("Enumeration")]
    ssd = write_ssd(tmp_path / "chain-j.ssd", components, connections)
    _, rows = run_cosim(ssd, 1.0, 0.1, record, jacobi=True)
    execution, index, refs = libcosim_execution(components, connections, 0.1)
    times = [0.1 * k for k in range(1, 11)]
    assert_close_to_libcosim(rows, libcosim_samples(execution, index, refs, record, times), record, times, 0.1)


# ---- start values an FMU does not keep --------------------------------------------------------

def python_host_env():
    """pythonfmu's wrapper library expects libpython in the process (it is made for Python hosts such
    as FMPy) and imports pythonfmu: a native master preloads libpython and points at the venv."""
    import os
    import site
    import sys
    import sysconfig
    env = dict(os.environ)
    env["LD_PRELOAD"] = os.path.join(sysconfig.get_config_var("LIBDIR"), sysconfig.get_config_var("LDLIBRARY"))
    env["PYTHONPATH"] = os.pathsep.join(site.getsitepackages() + [os.path.dirname(__file__)])
    env["PYTHONHOME"] = sys.base_prefix
    return env


@pytest.fixture(scope="module")
def picky_fmu(tmp_path_factory):
    import sys
    out = tmp_path_factory.mktemp("picky")
    subprocess.run([str(pathlib.Path(sys.executable).parent / "pythonfmu"), "build", "-f",
                    str(pathlib.Path(__file__).parent / "thirdparty" / "Picky.py"), "-d", str(out)], check=True,
                   stdout=subprocess.DEVNULL)
    return str(out / "Picky.fmu")


def test_start_values_survive_an_fmu_that_resets_them_in_setup_experiment(cosim, picky_fmu, tmp_path):
    ssd = write_ssd(tmp_path / "picky.ssd", [("p", picky_fmu, {"gain": 2.5, "share": 3.0})], [])
    run = subprocess.run([cosim, "run", str(ssd), "--stop", "0.1", "--step", "0.05", "--out", str(tmp_path / "p.csv"),
                          "--record", "p.y,p.gain,p.share"], env=python_host_env(), capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    _, rows = read_csv(tmp_path / "p.csv")
    # Set after fmi2SetupExperiment, the gain holds (set before it, it would read back 1.0).
    assert [r[1] for r in rows] == ["2.5"] * 3 and rows[0][2] == "2.5"
    # The clamped share is reported: instance, variable, value set, value read.
    assert "start value not held: p.share: set 3, reads 1 after initialization" in run.stderr, run.stderr
    strict = subprocess.run([cosim, "run", str(ssd), "--stop", "0.1", "--step", "0.05", "--strict"],
                            env=python_host_env(), capture_output=True, text=True)
    assert strict.returncode == 1
    assert "p.share: set 3, reads 1" in strict.stderr and "--strict" in strict.stderr, strict.stderr
    # FMPy sees the 20-sim behaviour: a value set before fmi2SetupExperiment is lost.
    f = Fmu(picky_fmu, "before", tmp_path)
    f.set("gain", 2.5)
    f.slave.setupExperiment(startTime=0.0)
    f.slave.enterInitializationMode()
    f.slave.exitInitializationMode()
    assert f.get("gain") == 1.0
    f.slave.terminate()
    f.slave.freeInstance()


# FMPy's columns cosim does not record: none (every FMI 3.0 output type is exchanged).
FMI3_NOT_EXCHANGED = {}


def fmpy_columns(result):
    """FMPy's result as cosim's columns: an array variable one column per element, `name[i,j]`."""
    columns = {}
    for name in result.dtype.names:
        values = np.asarray(result[name])
        if values.ndim == 1:
            columns[name] = [float(v) for v in values]
            continue
        shape = values.shape[1:]
        for flat in range(int(np.prod(shape))):
            index = np.unravel_index(flat, shape)
            label = f"{name}[{','.join(str(i + 1) for i in index)}]"
            columns[label] = [float(v) for v in values.reshape(len(values), -1)[:, flat]]
    return columns


@pytest.mark.parametrize("name", ["BouncingBall", "Dahlquist", "VanDerPol", "Feedthrough", "Stair", "Resource",
                                  "StateSpace"])
def test_fmi3_reference_fmus_run_alone_equal_fmpy(cosim, tmp_path, name):
    """`cosim run` of an FMI 3.0 Co-Simulation FMU as `fmpy simulate` runs it: the same output
    interval (fixedInternalStepSize first), the same points, every recorded value bit for bit (an
    array one column per element: StateSpace's y[1], y[2], y[3]); Stair ends where it asks to
    (terminateSimulation), its last point recorded, as FMPy does."""
    fmu = thirdparty(f"reference-fmus-3/{name}.fmu")
    header, rows = run_cosim(fmu, None, None, None)
    result = simulate_fmu(fmu, fmi_type="CoSimulation")
    theirs = fmpy_columns(result)
    assert len(rows) == len(result), (len(rows), len(result))
    # FMPy records no String or Binary outputs; cosim records every exchanged output (Binary as hex).
    assert set(header) - set(theirs) <= {"String_output", "Binary_output"}
    if "Binary_output" in header:
        assert {r[header.index("Binary_output")] for r in rows} == {"666f6f"}
    assert set(theirs) - set(header) == FMI3_NOT_EXCHANGED.get(name, set())
    for i, column in enumerate(header):
        if column not in theirs:
            continue
        ours = [float(r[i]) for r in rows]
        assert ours == theirs[column], column


def test_fmi2_fmi3_fmi2_feedthrough_chain_carries_every_exchanged_type(cosim, tmp_path):
    """FMI 2.0 Feedthrough -> FMI 3.0 Feedthrough -> FMI 2.0 Feedthrough in one SSP, connected by
    meaning (Real and Float64, Integer and Int32, Boolean, String, Enumeration), and the 3.0 FMU's
    narrower types into the 2.0 FMU where lossless (Float32 and Int8 into Real and Integer); equal
    to an FMPy FMU2Slave/FMU3Slave loop in cosim's order, bit for bit."""
    ft2 = thirdparty("reference-fmus/Feedthrough.fmu")
    ft3 = thirdparty("reference-fmus-3/Feedthrough.fmu")
    starts = {"Float64_continuous_input": 0.1, "Float64_discrete_input": -3.5, "Int32_input": 12,
              "Boolean_input": True, "String_input": "via FMI 3.0", "Enumeration_input": 2}
    middle = {"Float32_discrete_input": 0.25, "Int8_input": -7, "UInt16_input": 65535}
    components = [("a", ft2, starts), ("b", ft3, middle), ("c", ft2, {})]
    connections = [("a", o, "b", i) for o, i in FEEDTHROUGH_TYPES]
    narrower = {"Float64_discrete_output": "Float32_discrete_output", "Int32_output": "Int8_output"}
    connections += [("b", narrower.get(o, o), "c", i) for o, i in FEEDTHROUGH_TYPES]
    record = [f"{n}.{o}" for n in ("b", "c") for o, _ in FEEDTHROUGH_TYPES] + [
        "b.Float32_discrete_output", "b.Int8_output", "b.UInt16_output"]
    ssd = write_ssd(tmp_path / "chain.ssd", components, connections)
    header, rows = run_cosim(ssd, 1.0, 0.1, record)
    assert header == ["time"] + record
    python = fmpy_loop(tmp_path, components, connections, [["a"], ["b"], ["c"]], record, 1.0, 0.1)
    assert_same(rows, python)
    last = dict(zip(header, rows[-1]))
    assert last["c.String_output"] == "via FMI 3.0"
    assert last["c.Int32_output"] == "-7" and last["b.UInt16_output"] == "65535"
    assert float(last["c.Float64_discrete_output"]) == 0.25
    assert float(last["b.Float64_discrete_output"]) == -3.5


def test_inspect_shows_statespace_array_shapes_and_the_parameters_that_size_them(cosim):
    fmu = thirdparty("reference-fmus-3/StateSpace.fmu")
    text = subprocess.run([cosim, "inspect", fmu], capture_output=True, text=True, check=True).stdout
    assert "\n- A: 3 x 3 (A[1,1] ... A[3,3])\n" in text and "\n- y: 3 (y[1] ... y[3])\n" in text, text
    # Its states are an array: counted element by element.
    assert "Model Exchange: 3 continuous states (x[1], x[2], x[3])" in text, text
    assert "| n | UInt64 | structuralParameter | tunable |" in text
    assert "Structural parameters that size arrays" in text and "\n- n: 3\n" in text


def test_array_elements_are_set_and_recorded_as_fmpy_sets_the_arrays(cosim, tmp_path):
    """StateSpace's arrays (sized by its structural parameters' start values): elements set with
    --set VAR[i,j] and recorded with --record (commas inside brackets do not separate) give what FMPy
    gives for the whole arrays set to the same values."""
    fmu = thirdparty("reference-fmus-3/StateSpace.fmu")
    out = tmp_path / "ss.csv"
    subprocess.run([cosim, "-q", "run", fmu, "--out", out, "--set", "u[1]=5", "--set", "A[2,2]=0.5",
                    "--record", "y[1],y[2],A[2,2],y[3]"], check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    header, rows = read_csv(out)
    assert header == ["time", "y[1]", "y[2]", "A[2,2]", "y[3]"]
    theirs = fmpy_columns(simulate_fmu(fmu, fmi_type="CoSimulation",
                                       start_values={"u": [5.0, 2.0, 3.0], "A": [1, 0, 0, 0, 0.5, 0, 0, 0, 1]}))
    for i, column in enumerate(header):
        if column in theirs:
            assert [float(r[i]) for r in rows] == theirs[column], column
    assert all(float(r[3]) == 0.5 for r in rows)


def test_binary_values_pass_through_connections_untouched_and_are_written_as_hex(cosim, tmp_path):
    """FMI 3.0 Feedthrough -> FMI 3.0 Feedthrough, Binary to Binary: the bytes set at the first
    (hex in the SSP or on the command line) come out of the second unchanged, written to CSV as hex;
    a Binary is connected to a Binary only, and text that is not hex is refused naming it."""
    ft3 = thirdparty("reference-fmus-3/Feedthrough.fmu")
    record = ["a.Binary_output", "b.Binary_output", "b.String_output"]
    components = [("a", ft3, {"Binary_input": "00ff10a5", "String_input": "text"}), ("b", ft3, {})]
    connections = [("a", "Binary_output", "b", "Binary_input"), ("a", "String_output", "b", "String_input")]
    ssd = write_ssd(tmp_path / "binary.ssd", components, connections)
    header, rows = run_cli(cosim, ssd, tmp_path / "binary.csv", 1.0, 0.5, record)
    assert header == ["time"] + record
    assert all(r[1:] == ["00ff10a5", "00ff10a5", "text"] for r in rows), rows
    header, rows = run_cli(cosim, ssd, tmp_path / "set.csv", 1.0, 0.5, record, "--set", "a.Binary_input=DEADbeef")
    assert rows[-1][2] == "deadbeef"
    mixed = write_ssd(tmp_path / "mixed.ssd", components, [("a", "Binary_output", "b", "String_input")])
    p = subprocess.run([cosim, "run", str(mixed), "--stop", "1", "--out", str(tmp_path / "m.csv")],
                       capture_output=True, text=True)
    assert p.returncode == 1 and "a Binary connects to a Binary only" in p.stderr, p.stderr
    p = subprocess.run([cosim, "run", str(ssd), "--stop", "1", "--out", str(tmp_path / "x.csv"),
                        "--set", "a.Binary_input=12g"], capture_output=True, text=True)
    assert p.returncode == 1 and "`12g` is not a Binary value" in p.stderr, p.stderr


def test_64_bit_integers_pass_digit_for_digit_and_what_does_not_fit_is_refused_by_name(cosim, tmp_path):
    """FMI 3.0 Feedthrough -> FMI 3.0 Feedthrough, Int64, UInt32 and UInt64: values beyond f64's
    2^53 (and the largest UInt64 cosim carries, 2^63 - 1) come out of the second exactly, written
    digit for digit; an Int32 output feeds an Int64 input (lossless). A UInt64 above 2^63 - 1, a
    negative UInt32, and an Int64 too large for an FMI 2.0 Integer input are refused naming the
    variable or the FMU."""
    ft3 = thirdparty("reference-fmus-3/Feedthrough.fmu")
    ft2 = thirdparty("reference-fmus/Feedthrough.fmu")
    big, top = 2**62 + 1, 2**63 - 1
    record = ["b.Int64_output", "b.UInt32_output", "b.UInt64_output", "c.Int64_output"]
    components = [("a", ft3, {"Int32_input": -7}), ("b", ft3, {}), ("c", ft3, {})]
    connections = [("a", "Int64_output", "b", "Int64_input"), ("a", "UInt32_output", "b", "UInt32_input"),
                   ("a", "UInt64_output", "b", "UInt64_input"), ("a", "Int32_output", "c", "Int64_input")]
    ssd = write_ssd(tmp_path / "wide.ssd", components, connections)
    # SSP 1.0's Integer is 32 bits: the wide values come from the command line.
    wide = ["--set", f"a.Int64_input={big}", "--set", f"a.UInt32_input={2**32 - 1}", "--set", f"a.UInt64_input={top}"]
    header, rows = run_cli(cosim, ssd, tmp_path / "wide.csv", 1.0, 0.5, record, *wide)
    assert all(r[1:] == [str(big), str(2**32 - 1), str(top), "-7"] for r in rows), rows
    for setting, message in [("a.UInt64_input=9223372036854775808", "does not fit cosim's 64-bit integers"),
                             ("a.UInt32_input=-1", "UInt32_input is UInt32, which holds 0 to 4294967295")]:
        p = subprocess.run([cosim, "run", str(ssd), "--stop", "1", "--out", str(tmp_path / "x.csv"),
                            "--set", setting], capture_output=True, text=True)
        assert p.returncode == 1 and message in p.stderr, p.stderr
    narrow = write_ssd(tmp_path / "narrow.ssd", [components[0], ("d", ft2, {})],
                       [("a", "Int64_output", "d", "Int32_input")])
    p = subprocess.run([cosim, "run", str(narrow), "--stop", "1", "--out", str(tmp_path / "n.csv"), *wide[:2]],
                       capture_output=True, text=True)
    assert p.returncode == 1 and f"the value {big} for valueReference" in p.stderr \
        and "does not fit FMI 2.0's 32-bit Integer" in p.stderr, p.stderr


@pytest.mark.parametrize("name", ["BouncingBall", "Clocks", "Dahlquist", "Feedthrough", "Resource", "Roberts",
                                  "Stair", "StateSpace", "VanDerPol"])
def test_fmi3_reference_fmus_break_no_rule_of_the_variable_tables(cosim, name):
    """The FMI 3.0 rules (FMI 2.0's causality/variability and initial tables, one independent
    variable, start values, units) find nothing in the Reference FMUs, which `fmpy validate`
    passes."""
    p = subprocess.run([cosim, "inspect", thirdparty(f"reference-fmus-3/{name}.fmu")], capture_output=True,
                       text=True, check=True)
    assert "rule)" not in p.stdout, p.stdout


def test_an_fmi3_rule_broken_is_a_warning_and_with_strict_an_error(cosim, tmp_path):
    """Feedthrough with the start value of an input taken away: the run warns naming the
    variable, the rule and its section, and runs with the FMU's own value; --strict refuses it."""
    fmu = with_description(thirdparty("reference-fmus-3/Feedthrough.fmu"), tmp_path / "Feedthrough.fmu",
                           lambda xml: xml.replace('causality="input" start="0"', 'causality="input"', 1))
    rule = "needs a start value (FMI 3.0, 2.4.7); the FMU's own value is used"
    p = subprocess.run([cosim, "run", str(fmu), "--out", str(tmp_path / "o.csv")], capture_output=True, text=True)
    assert p.returncode == 0 and rule in p.stderr, p.stderr
    p = subprocess.run([cosim, "run", str(fmu), "--strict", "--out", str(tmp_path / "o.csv")], capture_output=True,
                       text=True)
    assert p.returncode == 1 and rule in p.stderr and "(--strict)" in p.stderr, p.stderr


def test_roberts_runs_alone_as_fmpy_runs_it_to_two_seconds(cosim, tmp_path):
    """Roberts (stiff; start 1e-5 s, stop 1e8 s at a 1e-3 s internal step: 1e11 steps, so run to 2
    s in both): the same 1,001 points, the same values within 1e-7. Not bit for bit: FMPy passes
    each step as the difference of two grid points, cosim the step itself; from a start of 1e-5 s
    the FMU's fixed internal grid then ends a step one substep apart at a few points (15 here)."""
    fmu = thirdparty("reference-fmus-3/Roberts.fmu")
    out = tmp_path / "Roberts.csv"
    subprocess.run([cosim, "-q", "run", fmu, "--out", out, "--stop", "2"], check=True)
    header, rows = read_csv(out)
    result = simulate_fmu(fmu, fmi_type="CoSimulation", stop_time=2.0)
    assert header == ["time", "y1", "y2", "y3"] and len(rows) == len(result) == 1001
    assert [float(r[0]) for r in rows] == list(result["time"])
    for i, name in enumerate(header[1:], 1):
        worst = max(abs(float(r[i]) - v) for r, v in zip(rows, result[name]))
        assert worst < 1e-7, (name, worst)
