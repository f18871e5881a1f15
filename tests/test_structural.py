"""FMI 3.0 structural parameters: cosim sets them in Configuration Mode (fmi3EnterConfigurationMode,
the values, fmi3ExitConfigurationMode) before the other start values, and where one sizes arrays
(`<Dimension valueReference>`) the arrays take the size given by `--set` or the system's parameter
bindings: one column per element, elements set, connected and recorded by their new names. An
array so resized has no start values (the description's are for its old size), so it is set and
connected whole or not at all. Checked on a C FMU of our own (tests/c/resizable.c) that refuses a
structural parameter outside Configuration Mode and any array not passed whole, against its closed
form and an FMPy FMU3Slave loop making the same calls. (The Reference FMU StateSpace cannot be
reconfigured: its v0.0.41 fmi3SetUInt64 refuses every call, in FMPy too.)"""
import csv
import subprocess

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

from made_fmus import build_fmu
from test_model_exchange import write_ssd

RESIZABLE_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Resizable" instantiationToken="{resizable}">
  <CoSimulation modelIdentifier="Resizable" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="2"
            min="1" max="8"/>
    <Float64 name="k" valueReference="2" causality="parameter" variability="fixed" start="1 2">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="u" valueReference="3" causality="input" start="0.5 0.25"><Dimension valueReference="1"/></Float64>
    <Float64 name="y" valueReference="4" causality="output"><Dimension valueReference="1"/></Float64>
    <Float64 name="total" valueReference="5" causality="output"/>
    <Float64 name="scale" valueReference="6" causality="structuralParameter" variability="fixed" start="1"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies=""/><Output valueReference="5" dependencies=""/>
  </ModelStructure>
</fmiModelDescription>"""


@pytest.fixture(scope="module")
def resizable(tmp_path_factory):
    """tests/c/resizable.c: y[i]' = scale k[i] u[i], i = 1 .. n."""
    return str(build_fmu("resizable.c", RESIZABLE_XML, tmp_path_factory.mktemp("resizable"), "Resizable"))


def run(cosim, fmu, out, *extra, stop=1.0, step=0.1):
    p = subprocess.run([cosim, "-v", "run", str(fmu), "--stop", repr(stop), "--step", repr(step), "--out", str(out),
                        *extra], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]], p.stderr


def fmu_defaults(i):
    """The FMU's own k[i] and u[i] (1-based) where nothing sets them."""
    return i, 0.5 ** i


def test_the_start_sizes_need_no_configuration_mode(cosim, resizable, tmp_path):
    """Without a value for n the arrays have the start value's size and their start values."""
    header, rows, log = run(cosim, resizable, tmp_path / "a.csv")
    assert header == ["time", "y[1]", "y[2]", "total"]
    assert "sized by" not in log
    t, y1, y2, total = rows[-1]
    assert (y1, y2, total) == pytest.approx((0.5 * t, 0.5 * t, t), rel=1e-12)


@pytest.mark.parametrize("n", [1, 4, 8])
def test_set_n_resizes_every_array_it_sizes(cosim, resizable, tmp_path, n):
    """`--set n=N`: y has N columns, each integrating the FMU's own k[i] u[i] (the resized arrays
    have no start values, so cosim sets none of their elements), and the log names the size."""
    header, rows, log = run(cosim, resizable, tmp_path / "a.csv", "--set", f"n={n}")
    assert header == ["time"] + [f"y[{i}]" for i in range(1, n + 1)] + ["total"]
    assert f"arrays sized by n = {n}" in log
    for r in rows:
        expected = [r[0] * k * u for k, u in map(fmu_defaults, range(1, n + 1))]
        assert r[1:-1] == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert r[-1] == pytest.approx(sum(expected), rel=1e-12, abs=1e-15)


def fmpy_loop(fmu, tmp_path, n, scale, k, u, stop, h):
    """An FMPy FMU3Slave making cosim's calls: Configuration Mode for the structural parameters,
    then the whole arrays, initialization, and per communication point the outputs read, then
    fmi3DoStep."""
    md = read_model_description(fmu)
    slave = FMU3Slave(guid=md.guid, unzipDirectory=extract(fmu, str(tmp_path / "fmpy")),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="r")
    slave.instantiate()
    slave.enterConfigurationMode()
    slave.setUInt64([1], [n])
    slave.setFloat64([6], [scale])
    slave.exitConfigurationMode()
    slave.setFloat64([2], k)
    slave.setFloat64([3], u)
    slave.enterInitializationMode(startTime=0.0, stopTime=stop)
    slave.exitInitializationMode()
    rows, steps = [], round(stop / h)
    for i in range(steps + 1):
        t = i * h
        rows.append([t] + slave.getFloat64([4], nValues=n) + slave.getFloat64([5]))
        if i < steps:
            slave.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    slave.terminate()
    slave.freeInstance()
    return rows


def test_a_resized_system_equals_an_fmpy_loop_in_configuration_mode_bit_for_bit(cosim, resizable, tmp_path):
    """n = 3 and scale = 2 (a structural parameter that sizes nothing) in Configuration Mode, every
    element of k and u set: every value equals FMPy's, bit for bit."""
    k, u = [0.5, -1.25, 3.0], [2.0, 0.125, -0.75]
    sets = ["--set", "n=3", "--set", "scale=2"]
    for name, values in (("k", k), ("u", u)):
        for i, v in enumerate(values, 1):
            sets += ["--set", f"{name}[{i}]={v!r}"]
    header, rows, _ = run(cosim, resizable, tmp_path / "a.csv", *sets, stop=2.0, step=0.05)
    assert header == ["time", "y[1]", "y[2]", "y[3]", "total"]
    expected = fmpy_loop(resizable, tmp_path, 3, 2.0, k, u, 2.0, 0.05)
    assert len(rows) == len(expected) == 41
    for mine, theirs in zip(rows, expected):
        assert mine[1:] == theirs[1:], (mine, theirs)
        assert mine[0] == pytest.approx(theirs[0], abs=1e-12)


def test_a_system_binding_sizes_the_arrays_and_connections_use_the_new_elements(cosim, resizable, tmp_path):
    """SSP parameter bindings give n = 3 to both instances; a's three outputs feed b's three
    inputs: b integrates what a's y were at each communication point."""
    connections = "".join(
        f'<ssd:Connection startElement="a" startConnector="y[{i}]" endElement="b" endConnector="u[{i}]"/>'
        for i in (1, 2, 3))
    ssd = write_ssd(tmp_path / "two.ssd", [("a", resizable, None, {"n": ("Integer", 3)}),
                                           ("b", resizable, None, {"n": ("Integer", 3)})], connections)
    inspected = subprocess.run([cosim, "inspect", str(ssd)], capture_output=True, text=True, check=True).stdout
    assert "runs as CoSimulation (implementation any); arrays sized by n = 3" in inspected
    assert "  a.y[3] -> b.u[3]" in inspected
    header, rows, log = run(cosim, ssd, tmp_path / "a.csv", "--record", "a.y[3],b.y[3],b.total")
    assert header == ["time", "a.y[3]", "b.y[3]", "b.total"]
    assert "component a: arrays sized by n = 3" in log and "component b: arrays sized by n = 3" in log
    # b.y[3]' = k[3] a.y[3] at the last point, a.y[3] = k[3] u[3] t: b.y[3] = 9/8 h sum_j (j h).
    h, k3, u3 = 0.1, *fmu_defaults(3)
    for j, (t, a3, b3, _) in enumerate(rows):
        assert a3 == pytest.approx(k3 * u3 * t, rel=1e-12, abs=1e-15)
        assert b3 == pytest.approx(k3 * k3 * u3 * h * h * j * (j - 1) / 2, rel=1e-12, abs=1e-15)


def test_a_connection_of_whole_arrays_is_one_per_element(cosim, resizable, tmp_path):
    """`a.y -> b.u` between arrays of one shape (n = 3 for both) is the three element connections;
    in SSP 2.0 its connectors may be declared arrays (<ssc:Dimension size>), checked against the
    FMU's. Arrays of different shapes, an array to a scalar, and a declared shape the FMU's array
    does not have are refused by name."""
    bound = {"n": ("Integer", 3)}
    elements = "".join(
        f'<ssd:Connection startElement="a" startConnector="y[{i}]" endElement="b" endConnector="u[{i}]"/>'
        for i in (1, 2, 3))
    whole = '<ssd:Connection startElement="a" startConnector="y" endElement="b" endConnector="u"/>'
    by_element = write_ssd(tmp_path / "elements.ssd", [("a", resizable, None, bound), ("b", resizable, None, bound)],
                           elements)
    by_array = write_ssd(tmp_path / "whole.ssd", [("a", resizable, None, bound), ("b", resizable, None, bound)],
                         whole)
    _, expected, _ = run(cosim, by_element, tmp_path / "e.csv")
    header, rows, _ = run(cosim, by_array, tmp_path / "w.csv")
    assert rows == expected and "b.y[3]" in header
    declared = by_array.read_text()
    dims = '<ssd:Connectors><ssd:Connector name="{}" kind="{}"><ssc:Float64><ssc:Dimension size="{}"/>' \
           '</ssc:Float64></ssd:Connector></ssd:Connectors>'
    two = (declared.replace('version="1.0" name="T">', 'version="2.0" name="T" '
                            'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">', 1)
           .replace(f'<ssd:Component name="a" source="{resizable}">',
                    f'<ssd:Component name="a" source="{resizable}">' + dims.format("y", "output", 3), 1)
           .replace(f'<ssd:Component name="b" source="{resizable}">',
                    f'<ssd:Component name="b" source="{resizable}">' + dims.format("u", "input", 3), 1))
    (tmp_path / "two.ssd").write_text(two)
    _, rows2, _ = run(cosim, tmp_path / "two.ssd", tmp_path / "2.csv")
    assert rows2 == expected

    def refused(ssd_text):
        (tmp_path / "bad.ssd").write_text(ssd_text)
        p = subprocess.run([cosim, "run", str(tmp_path / "bad.ssd"), "--stop", "1", "--out", str(tmp_path / "b.csv")],
                           capture_output=True, text=True)
        assert p.returncode == 1, p.stdout
        return p.stderr

    assert "connector y is declared an array of 2, and the FMU's is 3" in refused(
        two.replace('<ssc:Dimension size="3"/>', '<ssc:Dimension size="2"/>', 1))
    n4 = by_array.read_text().replace('<ssv:Integer value="3"/>', '<ssv:Integer value="4"/>', 1)
    assert "connection a.y -> b.u: the arrays' shapes differ (4 and 3)" in refused(n4)
    assert "connection a.y -> b.total: a.y is an array (3); b.total is not an array" in refused(
        by_array.read_text().replace('endConnector="u"', 'endConnector="total"'))


def test_an_ssp2_array_parameter_sets_the_resized_array_whole(cosim, resizable, tmp_path):
    """SSP 2.0 binds an array with one list, row-major: n = 3 and k, u given as lists in an SSP 2.0
    system give the CSV of the same values set element by element with --set."""
    k, u = "0.5 -1.25 3.0", "2.0 0.125 -0.75"
    ssd = write_ssd(tmp_path / "lists.ssd", [("Resizable", resizable, None, {
        "n": ("UInt64", 3), "scale": ("Float64", 2.0), "k": ("Float64", k), "u": ("Float64", u)})])
    ssd.write_text(ssd.read_text().replace('version="1.0"', 'version="2.0"'))
    from_ssp = run(cosim, ssd, tmp_path / "ssp.csv", "--record", "Resizable.y[1],Resizable.y[2],Resizable.y[3]")
    sets = ["--set", "n=3", "--set", "scale=2"]
    for name, values in (("k", k), ("u", u)):
        sets += [a for i, v in enumerate(values.split(), 1) for a in ("--set", f"{name}[{i}]={v}")]
    from_set = run(cosim, resizable, tmp_path / "set.csv", *sets)
    assert from_ssp[0] == ["time", "Resizable.y[1]", "Resizable.y[2]", "Resizable.y[3]"]
    assert [r[:4] for r in from_set[1]] == from_ssp[1] and from_set[1][-1][3] != 0
    short = write_ssd(tmp_path / "short.ssd", [("r", resizable, None, {"n": ("UInt64", 3), "k": ("Float64", "1 2")})])
    short.write_text(short.read_text().replace('version="1.0"', 'version="2.0"'))
    p = subprocess.run([cosim, "run", str(short), "--stop", "1"], capture_output=True, text=True)
    assert p.returncode == 1
    assert "parameter r.k (" in p.stderr and "the array k has 3 elements, and the parameter gives 2 value(s)" in p.stderr, \
        p.stderr


def test_a_resized_array_is_set_or_connected_whole_or_refused_by_name(cosim, resizable, tmp_path):
    """A resized array has no start values, so cosim cannot pass the elements it is not given:
    setting or connecting some elements only is refused, naming the element and the array."""
    p = subprocess.run([cosim, "run", resizable, "--set", "n=3", "--set", "k[2]=5"], capture_output=True, text=True)
    assert p.returncode == 1
    assert "Resizable.k[2] is set or connected, but the array k has no start values" in p.stderr, p.stderr
    assert "set or connect every element of k, or none" in p.stderr
    connection = '<ssd:Connection startElement="a" startConnector="y[1]" endElement="b" endConnector="u[1]"/>'
    ssd = write_ssd(tmp_path / "partial.ssd", [("a", resizable, None, {}),
                                               ("b", resizable, None, {"n": ("Integer", 3)})], connection)
    p = subprocess.run([cosim, "run", str(ssd), "--stop", "1"], capture_output=True, text=True)
    assert p.returncode == 1 and "b.u[1] is set or connected, but the array u has no start values" in p.stderr, \
        p.stderr


def test_elements_the_new_size_lacks_are_refused_by_name(cosim, resizable, tmp_path):
    """n = 1 leaves no y[2] and no u[2]: recording or setting them names the elements there are."""
    out = str(tmp_path / "a.csv")
    for extra in (["--record", "y[2]"], ["--set", "u[2]=1"]):
        p = subprocess.run([cosim, "run", resizable, "--set", "n=1", "--out", out, *extra],
                           capture_output=True, text=True)
        name = extra[1].split("=")[0]
        array = name[0]
        assert p.returncode == 1, p.stderr
        assert (f"`Resizable.{name}` (Resizable) is no element of the array {array}, which has {array}[1]; "
                "arrays sized by n = 1") in p.stderr, p.stderr


def test_a_size_the_fmu_refuses_stops_the_run_with_its_reason(cosim, resizable, tmp_path):
    """n = 9 is past the FMU's maximum: fmi3SetUInt64 fails in Configuration Mode, and the error
    names the start value, the call and what the FMU logged."""
    p = subprocess.run([cosim, "run", resizable, "--set", "n=9", "--out", str(tmp_path / "a.csv")],
                       capture_output=True, text=True)
    assert p.returncode == 1
    assert "setting start value n = 9" in p.stderr and "fmi3SetUInt64" in p.stderr, p.stderr
    assert "n must be 1 to 8" in p.stderr
    p = subprocess.run([cosim, "run", resizable, "--set", "n=-1"], capture_output=True, text=True)
    assert p.returncode == 1 and "n" in p.stderr and "UInt64" in p.stderr, p.stderr


def test_inspect_lists_structural_parameters_and_the_shapes_they_set(cosim, resizable):
    p = subprocess.run([cosim, "inspect", resizable], capture_output=True, text=True, check=True)
    assert "| n | UInt64 | structuralParameter | fixed |" in p.stdout
    assert "| scale | Float64 | structuralParameter | fixed |" in p.stdout
    assert "| y[2] | Float64 | output |" in p.stdout
    assert "Structural parameters that size arrays" in p.stdout and "\n- n: 2\n" in p.stdout
    assert "\n- k: 2 (k[1] ... k[2])\n- u: 2 (u[1] ... u[2])\n- y: 2 (y[1] ... y[2])\n" in p.stdout, p.stdout
