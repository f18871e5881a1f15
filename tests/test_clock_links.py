"""Output clocks connected to other FMUs' input clocks (triggered clocks), through cosim: the tick of
an output clock inside a communication step ends the step there for every FMU, the input clocks it
feeds tick at that time, and the clocked values go with it; a relay's output clock ticking because
its input clock did is passed on at the same time (superdense time). tests/c/relay.c: `out` ticks at
k * period and whenever `in` does; `stamp` (clocked by `out`) is the tick's time, or the value `in`
brought; each tick of `in` commits `received`, `received_at` and `count`."""
import csv
import subprocess

import pytest
from made_fmus import build_fmu, with_description
from test_model_exchange import write_ssd

RELAY_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Relay" instantiationToken="{relay}">
  <ModelExchange modelIdentifier="Relay"/>
  <CoSimulation modelIdentifier="Relay" canHandleVariableCommunicationStepSize="true" hasEventMode="true"
                canGetAndSetFMUState="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="period" valueReference="1" causality="parameter" variability="fixed" start="0"/>
    <Clock name="out" valueReference="2" causality="output" intervalVariability="triggered"/>
    <Clock name="in" valueReference="3" causality="input" intervalVariability="triggered"/>
    <Float64 name="u" valueReference="4" causality="input" variability="discrete" clocks="3" start="0"/>
    <Float64 name="stamp" valueReference="5" causality="output" variability="discrete" clocks="2"/>
    <Float64 name="received" valueReference="6" causality="output" variability="discrete"/>
    <Float64 name="received_at" valueReference="7" causality="output" variability="discrete"/>
    <Int32 name="count" valueReference="8" causality="output" variability="discrete"/>
    <Int32 name="ticks" valueReference="9" causality="output" variability="discrete"/>
    <Float64 name="history" valueReference="10" causality="output" variability="discrete" clocks="2">
      <Dimension start="2"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="4"/><Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/><Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/><Output valueReference="10" dependencies="4"/>
  </ModelStructure>
</fmiModelDescription>"""



@pytest.fixture(scope="module")
def relay_fmu(tmp_path_factory):
    return str(build_fmu("relay.c", RELAY_XML, tmp_path_factory.mktemp("relay"), "Relay"))


def link(a, b):
    """a's output clock to b's input clock, a's stamp to b's u."""
    return (f'<ssd:Connection startElement="{a}" startConnector="out" endElement="{b}" endConnector="in"/>'
            f'<ssd:Connection startElement="{a}" startConnector="stamp" endElement="{b}" endConnector="u"/>')


def chain(tmp_path, relay_fmu, interfaces, period=0.3):
    """a (ticking every `period`) -> b -> c, each through the interface given."""
    components = [(name, relay_fmu, implementation, {"period": ("Real", period)} if name == "a" else {})
                  for name, implementation in zip("abc", interfaces)]
    return write_ssd(tmp_path / "chain.ssd", components, link("a", "b") + link("b", "c"))


def run(cosim, ssd, out, stop=2.0, step=0.25, *extra):
    return subprocess.run([cosim, "-vv", "run", str(ssd), "--stop", repr(stop), "--step", repr(step), "--out",
                           str(out), *extra], capture_output=True, text=True)


def table(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], [[float(x) for x in r] for r in rows[1:]]


@pytest.mark.parametrize("interfaces", [("CoSimulation",) * 3, ("ModelExchange",) * 3,
                                        ("CoSimulation", "ModelExchange", "CoSimulation"),
                                        ("ModelExchange", "CoSimulation", "ModelExchange")])
@pytest.mark.parametrize("step", [0.25, 0.1, 0.3, 1.0])
def test_an_output_clock_triggers_the_input_clocks_it_feeds_where_it_ticks(cosim, relay_fmu, tmp_path, interfaces,
                                                                           step):
    """a's output clock ticks at k * 0.3 s, inside the communication steps (0.25, 0.1, 1.0) or at
    their ends (0.3): b's input clock ticks there and b takes a's stamp, and b's output clock (its
    relay) makes c's tick at the same time with the value b passed. Between ticks the counts and
    the values hold; nothing is quantized to the communication step."""
    out = tmp_path / "chain.csv"
    p = run(cosim, chain(tmp_path, relay_fmu, interfaces), out, 2.0, step)
    assert p.returncode == 0, p.stderr
    header, rows = table(out)
    col = {name: header.index(name) for name in header}
    assert len(rows) == round(2.0 / step) + 1
    for row in rows:
        t = row[0]
        ticks = [k * 0.3 for k in range(1, 8) if k * 0.3 <= t + 1e-12]
        last = ticks[-1] if ticks else 0.0
        for name in "bc":
            assert row[col[f"{name}.count"]] == len(ticks), (name, t)
            assert row[col[f"{name}.received"]] == last, (name, t)  # the value, passed unchanged
            assert row[col[f"{name}.received_at"]] == pytest.approx(last, abs=1e-12), (name, t)
        assert row[col["a.ticks"]] == row[col["b.ticks"]] == row[col["c.ticks"]] == len(ticks)
        assert row[col["a.count"]] == 0
        # A clocked array, read whole at its clock's ticks and held between them.
        for name in "abc":
            assert row[col[f"{name}.history[1]"]] == row[col[f"{name}.stamp"]], (name, t)
            assert row[col[f"{name}.history[2]"]] == len(ticks), (name, t)
    log = p.stdout + p.stderr
    assert log.count("clock tick a.out -> b.in") == log.count("clock tick b.out -> c.in") == 6


def test_an_ssp2_system_with_clock_connectors_runs_as_the_ssp1_one(cosim, relay_fmu, tmp_path):
    """The chain as SSP 2.0 writes it: each component declares its clocks as <ssc:Clock> connectors
    (kind as the FMU's causality) beside its Float64 ones; the CSV is the SSP 1.0 system's, byte for
    byte."""
    def component(name, period):
        connectors = "".join(f'<ssd:Connector name="{n}" kind="{kind}">{ty}</ssd:Connector>' for n, kind, ty in (
            ("out", "output", "<ssc:Clock/>"), ("in", "input", "<ssc:Clock/>"),
            ("u", "input", "<ssc:Float64/>"), ("stamp", "output", "<ssc:Float64/>")))
        binding = ("<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>"
                   '<ssv:ParameterSet version="2.0" name="p"><ssv:Parameters><ssv:Parameter name="period">'
                   f'<ssv:Float64 value="{period}"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>'
                   "</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>") if period else ""
        return (f'<ssd:Component name="{name}" source="{relay_fmu}"><ssd:Connectors>{connectors}</ssd:Connectors>'
                f'{binding}</ssd:Component>')
    ssd = tmp_path / "chain2.ssd"
    ssd.write_text(
        '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
        'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="2.0" name="T">'
        f'<ssd:System name="T"><ssd:Elements>{component("a", 0.3)}{component("b", 0)}{component("c", 0)}'
        f'</ssd:Elements><ssd:Connections>{link("a", "b")}{link("b", "c")}</ssd:Connections></ssd:System>'
        '</ssd:SystemStructureDescription>')
    out1, out2 = tmp_path / "one.csv", tmp_path / "two.csv"
    for ssd_file, out in ((chain(tmp_path, relay_fmu, (None,) * 3), out1), (ssd, out2)):
        p = run(cosim, ssd_file, out, 2.0, 0.25)
        assert p.returncode == 0, p.stderr
    assert out2.read_bytes() == out1.read_bytes()
    header, rows = table(out2)
    assert rows[-1][header.index("c.received_at")] == pytest.approx(1.8, abs=1e-12)


@pytest.mark.parametrize("interfaces", [("CoSimulation", "CoSimulation"), ("ModelExchange", "CoSimulation"),
                                        ("CoSimulation", "ModelExchange")])
def test_two_clock_sources_ticking_apart_inside_one_step_each_tick_where_they_do(cosim, relay_fmu, tmp_path,
                                                                                 interfaces):
    """a ticks every 0.3 s and d every 0.35 s, each triggering its own receiver, at steps of 1 s: a
    source that can get and set its FMU state (Co-Simulation here) tries its step first and puts it
    back (fmi3GetFMUState, fmi3DoStep, fmi3SetFMUState), so that the step ends at the earlier
    tick for all; one that cannot (Model Exchange) steps for real before it. b and e tick at
    their sources' times exactly."""
    components = [("a", relay_fmu, interfaces[0], {"period": ("Real", 0.3)}), ("b", relay_fmu, None, {}),
                  ("d", relay_fmu, interfaces[1], {"period": ("Real", 0.35)}), ("e", relay_fmu, None, {})]
    ssd = write_ssd(tmp_path / "two.ssd", components, link("a", "b") + link("d", "e"))
    out = tmp_path / "two.csv"
    p = run(cosim, ssd, out, 2.0, 1.0)
    assert p.returncode == 0, p.stderr
    header, rows = table(out)
    for row in rows:
        for receiver, period in (("b", 0.3), ("e", 0.35)):
            ticks = [k * period for k in range(1, 8) if k * period <= row[0] + 1e-12]
            assert row[header.index(f"{receiver}.count")] == len(ticks), (receiver, row[0])
            assert row[header.index(f"{receiver}.received_at")] == pytest.approx(ticks[-1] if ticks else 0.0,
                                                                                abs=1e-12), (receiver, row[0])


def test_two_clock_sources_that_cannot_try_a_step_ticking_apart_are_refused_by_name(cosim, relay_fmu, tmp_path):
    """The same as Co-Simulation FMUs that cannot get and set their state: the step from 0.3 takes
    a to its next tick at 0.6 before d stops at 0.35. cosim does not step an FMU back, so it stops
    there naming both, rather than exchanging with a ahead of the others."""
    stateless = with_description(relay_fmu, tmp_path / "Stateless.fmu",
                                 lambda xml: xml.replace('canGetAndSetFMUState="true"', ""))
    components = [("a", stateless, "CoSimulation", {"period": ("Real", 0.3)}), ("b", relay_fmu, None, {}),
                  ("d", stateless, "CoSimulation", {"period": ("Real", 0.35)}), ("e", relay_fmu, None, {})]
    ssd = write_ssd(tmp_path / "two.ssd", components, link("a", "b") + link("d", "e"))
    p = run(cosim, ssd, tmp_path / "two.csv", 2.0, 1.0)
    assert p.returncode == 1
    assert ("an output clock of d ticked at t = 0.35, inside a step that a had already taken to t = 0.6; "
            "cosim cannot step an FMU back") in p.stderr


def test_inspect_lists_the_clock_connections(cosim, relay_fmu, tmp_path):
    p = subprocess.run([cosim, "inspect", str(chain(tmp_path, relay_fmu, (None,) * 3))], capture_output=True,
                       text=True, check=True)
    assert "clock connections (the input clock ticks where the output clock does):\n  a.out -> b.in\n  b.out -> c.in" \
        in p.stdout
    assert "  a.stamp -> b.u" in p.stdout


def test_without_clock_connections_nothing_is_triggered_and_the_step_is_not_cut(cosim, relay_fmu, tmp_path):
    """The same FMUs with only the values connected: b's input clock never ticks, its clocked
    input never passes, and a's ticks inside the steps are handled inside a alone."""
    components = [("a", relay_fmu, "CoSimulation", {"period": ("Real", 0.3)}), ("b", relay_fmu, "CoSimulation", {})]
    ssd = write_ssd(tmp_path / "values.ssd", components,
                    '<ssd:Connection startElement="a" startConnector="stamp" endElement="b" endConnector="u"/>')
    out = tmp_path / "values.csv"
    p = run(cosim, ssd, out)
    assert p.returncode == 0, p.stderr
    header, rows = table(out)
    assert rows[-1][header.index("a.ticks")] == 6
    assert rows[-1][header.index("b.count")] == 0


def test_clock_connections_that_cannot_be_are_refused_by_name(cosim, relay_fmu, tmp_path):
    """Two output clocks, a clock to a value, an input clock with two sources, and a source that
    cannot report its output clocks (Co-Simulation without Event Mode) are each refused naming the
    connection."""
    out = tmp_path / "x.csv"

    def refused(connections, components=None):
        components = components or [("a", relay_fmu, None, {"period": ("Real", 0.3)}), ("b", relay_fmu, None, {}),
                                    ("c", relay_fmu, None, {})]
        p = run(cosim, write_ssd(tmp_path / "bad.ssd", components, connections), out)
        assert p.returncode == 1, p.stdout
        return p.stderr

    def connect(a, ka, b, kb):
        return f'<ssd:Connection startElement="{a}" startConnector="{ka}" endElement="{b}" endConnector="{kb}"/>'

    assert "the clocks are output and output: a clock connection goes from an output clock to an input clock" in \
        refused(connect("a", "out", "b", "out"))
    assert "a.out is a clock and b.u is not: a clock connects only to a clock" in refused(connect("a", "out", "b", "u"))
    assert "c.in has more than one source clock: a.out and b.out" in \
        refused(connect("a", "out", "c", "in") + connect("b", "out", "c", "in"))
    no_event_mode = tmp_path / "RelayNoEventMode.fmu"
    import zipfile
    with zipfile.ZipFile(relay_fmu) as src, zipfile.ZipFile(no_event_mode, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'hasEventMode="true"', b'hasEventMode="false"')
            dst.writestr(item, data)
    e = refused(connect("a", "out", "b", "in"),
                [("a", str(no_event_mode), "CoSimulation", {}), ("b", relay_fmu, None, {})])
    assert "clock connection a.out -> b.in: a (Relay) is a Co-Simulation FMU without Event Mode" in e
