"""Seeds for the loaders' fuzz target (fuzz/fuzz_targets/loaders.rs), one file per input, the first
byte naming the loader. `--ours DIR` writes the ones made from this project's own files (the
committed corpus); `--thirdparty DIR` writes the third-party FMUs' model descriptions, read from
wherever the testdata crate finds them at run time (they are test data, never copied into the repository)."""
import argparse
import hashlib
import io
import pathlib
import zipfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
      'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
      'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
      'xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping"')


def ssd(body, extra=""):
    return f'<ssd:SystemStructureDescription {NS} version="1.0" name="S">{body}{extra}</ssd:SystemStructureDescription>'


def values(params):
    inner = "".join(f'<ssv:Parameter name="{n}"><ssv:{t} value="{v}"/></ssv:Parameter>' for n, t, v in params)
    return ('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p">'
            f'<ssv:Parameters>{inner}</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>'
            '</ssd:ParameterBindings>')


SYSTEMS = [
    ssd('<ssd:System name="S"><ssd:Elements><ssd:Component name="plant" source="SpherePlant.fmu">'
        + values([("R", "Real", "0.3"), ("x0", "Real", "2.5")]) + '</ssd:Component>'
        '<ssd:Component name="controller" source="SphereController.fmu"/></ssd:Elements><ssd:Connections>'
        '<ssd:Connection startElement="plant" startConnector="x" endElement="controller" endConnector="x"/>'
        '<ssd:Connection startElement="controller" startConnector="motor1_speed" endElement="plant" endConnector="motor1_speed"/>'
        '</ssd:Connections></ssd:System>', '<ssd:DefaultExperiment startTime="0" stopTime="10"/>'),
    ssd('<ssd:System name="root"><ssd:Connectors><ssd:Connector name="p" kind="parameter"><ssc:Real unit="km"/></ssd:Connector></ssd:Connectors>'
        + values([("p", "Real", "1"), ("sub.c.R", "Real", "0.2"), ("sub.c.trajectory", "Integer", "1")]) +
        '<ssd:Elements><ssd:System name="sub"><ssd:Connectors><ssd:Connector name="q" kind="input"/></ssd:Connectors>'
        '<ssd:Elements><ssd:Component name="c" source="A.fmu" implementation="CoSimulation"><ssd:Connectors>'
        '<ssd:Connector name="x" kind="input"><ssc:Real unit="m"/></ssd:Connector></ssd:Connectors></ssd:Component></ssd:Elements>'
        '<ssd:Connections><ssd:Connection startConnector="q" endElement="c" endConnector="x"/></ssd:Connections></ssd:System>'
        '</ssd:Elements><ssd:Connections><ssd:Connection startConnector="p" endElement="sub" endConnector="q" suppressUnitConversion="false">'
        '<ssc:LinearTransformation factor="2" offset="3"/></ssd:Connection></ssd:Connections></ssd:System>',
        '<ssd:Units><ssc:Unit name="km"><ssc:BaseUnit m="1" factor="1000"/></ssc:Unit><ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit></ssd:Units>'),
    ssd('<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"/><ssd:Component name="b" source="B.fmu"/></ssd:Elements>'
        '<ssd:Connections><ssd:Connection startElement="a" startConnector="x" endElement="b" endConnector="trajectory">'
        '<ssc:IntegerMappingTransformation><ssc:MapEntry source="1" target="2"/></ssc:IntegerMappingTransformation></ssd:Connection>'
        '<ssd:Connection startElement="b" startConnector="y" endElement="a" endConnector="x">'
        '<ssc:BooleanMappingTransformation><ssc:MapEntry source="true" target="false"/></ssc:BooleanMappingTransformation></ssd:Connection>'
        '<ssd:Connection startElement="b" startConnector="psi" endElement="a" endConnector="beta">'
        '<ssc:EnumerationMappingTransformation><ssc:MapEntry source="A" target="B"/></ssc:EnumerationMappingTransformation></ssd:Connection>'
        '</ssd:Connections></ssd:System>'),
    ssd('<ssd:System name="S"><ssd:ParameterBindings><ssd:ParameterBinding prefix="a."><ssd:ParameterValues>'
        '<ssv:ParameterSet version="1.0" name="p"><ssv:Parameters><ssv:Parameter name="g"><ssv:Real value="2" unit="km"/></ssv:Parameter>'
        '<ssv:Parameter name="s"><ssv:String value="Euler"/></ssv:Parameter><ssv:Parameter name="e"><ssv:Enumeration value="Option 1"/></ssv:Parameter>'
        '<ssv:Parameter name="b"><ssv:Boolean value="true"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues>'
        '<ssd:ParameterMapping><ssm:ParameterMapping version="1.0"><ssm:MappingEntry source="a.g" target="a.R">'
        '<ssc:LinearTransformation factor="0.5"/></ssm:MappingEntry></ssm:ParameterMapping></ssd:ParameterMapping>'
        '</ssd:ParameterBinding></ssd:ParameterBindings><ssd:Elements><ssd:Component name="a" source="A.fmu"/></ssd:Elements></ssd:System>'),
    ssd('<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"><ssd:ParameterBindings>'
        '<ssd:ParameterBinding source="values.ssv"><ssd:ParameterMapping source="map.ssm"/></ssd:ParameterBinding>'
        '</ssd:ParameterBindings></ssd:Component></ssd:Elements></ssd:System>'),
]
SSV = ('<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="v">'
       '<ssv:Parameters><ssv:Parameter name="R"><ssv:Real value="0.25"/></ssv:Parameter></ssv:Parameters></ssv:ParameterSet>')
SSM = ('<ssm:ParameterMapping xmlns:ssm="http://ssp-standard.org/SSP1/SystemStructureParameterMapping" version="1.0">'
       '<ssm:MappingEntry source="R" target="R"/></ssm:ParameterMapping>')


def ssp2(text):
    """The same system as SSP 2.0 writes it: version 2.0, FMI 3.0 types, a clock connector."""
    for old, new in (('version="1.0"', 'version="2.0"'), ("<ssc:Real", "<ssc:Float64"), ("<ssv:Real", "<ssv:Float64"),
                     ("<ssv:Integer", "<ssv:Int32"), ("<ssd:Connectors>", '<ssd:Connectors><ssd:Connector name="tick" '
                                                                           'kind="input"><ssc:Clock/></ssd:Connector>')):
        text = text.replace(old, new)
    return text


def archive(entries):
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries:
            z.writestr(name, data)
    return out.getvalue()


def write(folder, data):
    (folder / hashlib.sha1(data).hexdigest()).write_bytes(data)


def ours(folder):
    folder_md = ROOT / "modelDescription"
    descriptions = [p.read_bytes() for p in sorted(folder_md.glob("*.xml")) + sorted(folder_md.glob("fmi3/*.xml"))]
    for md in descriptions:
        write(folder, b"\x00" + md)
        for s in SYSTEMS[:4]:
            write(folder, b"\x03" + md + b"\x00" + s.encode())
    for s in SYSTEMS:
        write(folder, b"\x01" + s.encode())
        write(folder, b"\x01" + ssp2(s).encode())
    for s in SYSTEMS:
        write(folder, b"\x02" + archive([("SystemStructure.ssd", s), ("values.ssv", SSV), ("map.ssm", SSM)]))
    write(folder, b"\x02" + archive([("SystemStructure.ssd", SYSTEMS[0]), ("../escape.txt", "x")]))
    write(folder, b"\x02not a zip")
    write(folder, b"\x01<ssd:SystemStructureDescription")
    write(folder, b"\x00<fmiModelDescription fmiVersion=\"2.0\"/>")
    write(folder, b"\x00<fmiModelDescription fmiVersion=\"3.0\" instantiationToken=\"t\"/>")
    write(folder, b"\x00" + EVERY_FMI3_TYPE.encode())
    for system in SYSTEMS3:
        write(folder, b"\x01" + system.encode())
        write(folder, b"\x03" + EVERY_FMI3_TYPE.encode() + b"\x00" + system.encode())


# FMI 3.0 as the Reference FMUs use it: every type, an alias, arrays sized by a structural
# parameter, clocks and clocked variables, ModelStructure by value reference.
EVERY_FMI3_TYPE = (
    '<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}">'
    '<ModelExchange modelIdentifier="M"/><CoSimulation modelIdentifier="M" fixedInternalStepSize="0.1" hasEventMode="true"/>'
    '<TypeDefinitions><Float64Type name="L" unit="m" nominal="2"/><EnumerationType name="O"><Item name="a" value="1"/>'
    '</EnumerationType></TypeDefinitions><ModelVariables>'
    '<Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>'
    '<Float32 name="f" valueReference="1" causality="input" start="0"/>'
    '<Float64 name="x" valueReference="2" causality="output" declaredType="L"><Alias name="x2"/></Float64>'
    '<Float64 name="der(x)" valueReference="3" derivative="2"/>'
    '<Int8 name="i8" valueReference="4" causality="input" start="0"/><UInt64 name="u64" valueReference="5" causality="output"/>'
    '<Boolean name="b" valueReference="6" causality="input" start="true"/>'
    '<String name="s" valueReference="7" causality="input"><Start value="x"/></String>'
    '<Binary name="bin" valueReference="8" causality="input"><Start value="0f"/></Binary>'
    '<Enumeration name="e" valueReference="9" causality="input" declaredType="O" start="1"/>'
    '<Clock name="c" valueReference="10" causality="input" intervalVariability="constant" intervalDecimal="1"/>'
    '<Int32 name="k" valueReference="11" causality="output" clocks="10"/>'
    '<UInt64 name="n" valueReference="12" causality="structuralParameter" variability="fixed" start="2"/>'
    '<Float64 name="a" valueReference="13" causality="output"><Dimension valueReference="12"/><Dimension start="2"/></Float64>'
    '<Clock name="out" valueReference="14" causality="output" intervalVariability="triggered"/>'
    '<Clock name="in" valueReference="15" causality="input" intervalVariability="triggered" priority="1"/>'
    '<Float64 name="ua" valueReference="16" causality="input" start="0 0 0 0"><Dimension start="2"/><Dimension start="2"/>'
    '</Float64>'
    '<String name="names" valueReference="17" causality="input"><Dimension start="2"/><Start value="a b"/><Start value=""/>'
    '</String><Binary name="blobs" valueReference="18" causality="input"><Dimension start="2"/><Start value="00"/>'
    '<Start value="ff"/></Binary>'
    '<Float64 name="held" valueReference="19" causality="output" clocks="14"><Dimension start="2"/></Float64>'
    '</ModelVariables><ModelStructure><Output valueReference="2" dependencies="1 4"/><Output valueReference="5"/>'
    '<ContinuousStateDerivative valueReference="3"/><InitialUnknown valueReference="2"/><EventIndicator valueReference="2"/>'
    '</ModelStructure></fmiModelDescription>')

def version2(text):
    return text.replace('version="1.0"', 'version="2.0"')


# SSP 2.0 systems of two instances of EVERY_FMI3_TYPE: a clock connection, whole-array connections
# with array connectors, Binary and array parameters.
SYSTEMS3 = [
    version2(ssd('<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu" implementation="ScheduledExecution">'
             '<ssd:Connectors><ssd:Connector name="a" kind="output"><ssc:Float64><ssc:Dimension size="2"/>'
             '<ssc:Dimension size="2"/></ssc:Float64></ssd:Connector><ssd:Connector name="out" kind="output"><ssc:Clock/>'
             '</ssd:Connector><ssd:Connector name="bin" kind="input"><ssc:Binary/></ssd:Connector></ssd:Connectors>'
             + values([("bin", "Binary", "0A0b"), ("ua", "Float64", "1 2 3 4")]) + '</ssd:Component>'
             '<ssd:Component name="b" source="A.fmu"/></ssd:Elements><ssd:Connections>'
             '<ssd:Connection startElement="a" startConnector="out" endElement="b" endConnector="in"/>'
             '<ssd:Connection startElement="a" startConnector="a" endElement="b" endConnector="ua"/>'
             '</ssd:Connections></ssd:System>')),
    version2(ssd('<ssd:System name="S"><ssd:Elements><ssd:Component name="a" source="A.fmu"/>'
             '<ssd:Component name="b" source="A.fmu"/></ssd:Elements><ssd:Connections>'
             '<ssd:Connection startElement="a" startConnector="out" endElement="b" endConnector="c"/>'
             '<ssd:Connection startElement="a" startConnector="held" endElement="b" endConnector="f"/>'
             '</ssd:Connections></ssd:System>')),
]


def thirdparty(folder):
    import testdata
    found = testdata.locate("reference-fmus", "reference-fmus-3", "osp-quarter-truck")
    for name, (path, why) in found.items():
        if path is None:
            print(f"loader seeds: {name} skipped: {why}")
    fmus = [fmu for path, _ in found.values() if path for fmu in pathlib.Path(path).glob("*.fmu")]
    for fmu in sorted(fmus):
        with zipfile.ZipFile(fmu) as z:
            md = z.read("modelDescription.xml")
        write(folder, b"\x00" + md)
        write(folder, b"\x03" + md + b"\x00" + SYSTEMS[2].encode())


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--ours")
    parser.add_argument("--thirdparty")
    args = parser.parse_args()
    for path, make in ((args.ours, ours), (args.thirdparty, thirdparty)):
        if path:
            folder = pathlib.Path(path)
            folder.mkdir(parents=True, exist_ok=True)
            make(folder)
