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
