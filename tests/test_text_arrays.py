"""FMI 3.0 String and Binary arrays through cosim, with a C FMU of our own (tests/c/texts.c) that
refuses an array not set or read whole: `names` (String[2]) and `blobs` (Binary[2]) in; `echo`
(names reversed), `joined`, `bytes` (blobs reversed) and `total` out. Each element is a column, a
Binary as hex; `--set` and connections take elements; the other elements keep their values."""
import csv
import subprocess

import pytest
from made_fmus import build_fmu
from test_model_exchange import write_ssd

TEXTS_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Texts" instantiationToken="{texts}">
  <CoSimulation modelIdentifier="Texts" canHandleVariableCommunicationStepSize="true"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <String name="names" valueReference="1" causality="input" variability="discrete">
      <Dimension start="2"/><Start value="a"/><Start value="b c"/>
    </String>
    <Binary name="blobs" valueReference="2" causality="input" variability="discrete">
      <Dimension start="2"/><Start value="00ff"/><Start value=""/>
    </Binary>
    <String name="echo" valueReference="3" causality="output" variability="discrete"><Dimension start="2"/></String>
    <String name="joined" valueReference="4" causality="output" variability="discrete"/>
    <Binary name="bytes" valueReference="5" causality="output" variability="discrete"><Dimension start="2"/></Binary>
    <Int32 name="total" valueReference="6" causality="output" variability="discrete"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies="1"/><Output valueReference="4" dependencies="1"/>
    <Output valueReference="5" dependencies="2"/><Output valueReference="6" dependencies="2"/>
  </ModelStructure>
</fmiModelDescription>"""


@pytest.fixture(scope="module")
def texts_fmu(tmp_path_factory):
    return str(build_fmu("texts.c", TEXTS_XML, tmp_path_factory.mktemp("texts"), "Texts"))


def last_row(cosim, model, tmp_path, *extra):
    out = tmp_path / "texts.csv"
    p = subprocess.run([cosim, "run", str(model), "--stop", "0.2", "--step", "0.1", "--out", str(out), *extra],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    return dict(zip(rows[0], rows[-1]))


def test_string_and_binary_arrays_are_columns_per_element_with_their_start_values(cosim, texts_fmu, tmp_path):
    row = last_row(cosim, texts_fmu, tmp_path, "--record", "names[1],names[2],blobs[1],blobs[2],echo[1],echo[2],"
                                                         "joined,bytes[1],bytes[2],total")
    assert row == {"time": "0.2", "names[1]": "a", "names[2]": "b c", "blobs[1]": "00ff", "blobs[2]": "",
                   "echo[1]": "b c", "echo[2]": "a", "joined": "a|b c", "bytes[1]": "", "bytes[2]": "00ff",
                   "total": "2"}


def test_set_takes_one_element_and_the_other_keeps_its_value(cosim, texts_fmu, tmp_path):
    row = last_row(cosim, texts_fmu, tmp_path, "--set", "names[1]=x y", "--set", "blobs[2]=C0FFEE")
    assert (row["joined"], row["echo[1]"], row["echo[2]"]) == ("x y|b c", "b c", "x y")
    assert (row["bytes[1]"], row["bytes[2]"], row["total"]) == ("c0ffee", "00ff", "5")
    p = subprocess.run([cosim, "run", texts_fmu, "--set", "blobs[1]=abc", "--out", str(tmp_path / "x.csv")],
                       capture_output=True, text=True)
    assert p.returncode == 1 and "`abc` is not a Binary value" in p.stderr, p.stderr


def test_arrays_connect_element_by_element_and_binaries_pass_unchanged(cosim, texts_fmu, tmp_path):
    """a's echo (its names reversed) feeds b's names crosswise and a's bytes b's blobs: b's echo is
    a's names reversed twice over, b's bytes a's blobs reversed twice, byte for byte."""
    connections = "".join(
        f'<ssd:Connection startElement="a" startConnector="{o}" endElement="b" endConnector="{i}"/>'
        for o, i in (("echo[1]", "names[2]"), ("echo[2]", "names[1]"), ("bytes[1]", "blobs[2]"),
                     ("bytes[2]", "blobs[1]")))
    ssd = write_ssd(tmp_path / "two.ssd", [("a", texts_fmu, None, {}), ("b", texts_fmu, None, {})], connections)
    row = last_row(cosim, ssd, tmp_path, "--set", "a.names[2]=é ü", "--set", "a.blobs[2]=00000001")
    assert (row["b.echo[1]"], row["b.echo[2]"], row["b.joined"]) == ("é ü", "a", "a|é ü")
    assert (row["b.bytes[1]"], row["b.bytes[2]"], row["b.total"]) == ("00000001", "00ff", "6")


def ssp2(tmp_path, texts_fmu, parameters, connectors_b=""):
    """a -> b (a's bytes into b's blobs, element by element) as SSP 2.0, with `parameters` bound to
    a and b's connectors declared as given."""
    binding = ("<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>"
               f'<ssv:ParameterSet version="2.0" name="p"><ssv:Parameters>{parameters}</ssv:Parameters>'
               "</ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>")
    connections = "".join(
        f'<ssd:Connection startElement="a" startConnector="bytes[{k}]" endElement="b" endConnector="blobs[{k}]"/>'
        for k in (1, 2))
    path = tmp_path / "binary2.ssd"
    path.write_text(
        '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
        'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="2.0" name="T">'
        f'<ssd:System name="T"><ssd:Elements><ssd:Component name="a" source="{texts_fmu}">{binding}</ssd:Component>'
        f'<ssd:Component name="b" source="{texts_fmu}"><ssd:Connectors>{connectors_b}</ssd:Connectors></ssd:Component>'
        f'</ssd:Elements><ssd:Connections>{connections}</ssd:Connections></ssd:System>'
        '</ssd:SystemStructureDescription>')
    return path


def test_ssp2_binary_parameters_and_connectors(cosim, texts_fmu, tmp_path):
    """<ssv:Binary> sets a Binary array element by element (<ssv:Value>, either case of hex digits)
    and a scalar-bound <ssv:Binary value> one element; <ssc:Binary> connectors are checked against
    the FMU's variables. A Binary value for a String variable, a String that is not hexadecimal
    bytes for a Binary one (SSP 1.0 has no Binary: hex text sets one), and a Binary connector on a
    String variable are refused by name."""
    binary_in = "".join(f'<ssd:Connector name="blobs[{k}]" kind="input"><ssc:Binary/></ssd:Connector>' for k in (1, 2))
    ssd = ssp2(tmp_path, texts_fmu, '<ssv:Parameter name="blobs"><ssv:Binary><ssv:Value value="0A0B"/>'
               '<ssv:Value value="ff"/></ssv:Binary></ssv:Parameter>', binary_in)
    row = last_row(cosim, ssd, tmp_path)
    assert (row["a.bytes[1]"], row["a.bytes[2]"], row["a.total"]) == ("ff", "0a0b", "3")
    assert (row["b.bytes[1]"], row["b.bytes[2]"], row["b.total"]) == ("0a0b", "ff", "3")

    def refused(parameters, connectors=""):
        p = subprocess.run([cosim, "run", str(ssp2(tmp_path, texts_fmu, parameters, connectors)), "--stop", "1", "--out",
                            str(tmp_path / "x.csv")], capture_output=True, text=True)
        assert p.returncode == 1, p.stdout
        return p.stderr

    assert "blobs[1] is Binary: `0g` is not hexadecimal bytes" in refused(
        '<ssv:Parameter name="blobs[1]"><ssv:String value="0g"/></ssv:Parameter>')
    assert "names[1] is a String: a Binary value (<ssv:Binary>) does not fit it" in refused(
        '<ssv:Parameter name="names[1]"><ssv:Binary value="00"/></ssv:Parameter>')
    assert "connector names[1] is declared Binary but the FMU's variable is String" in refused(
        "", '<ssd:Connector name="names[1]" kind="input"><ssc:Binary/></ssd:Connector>')
