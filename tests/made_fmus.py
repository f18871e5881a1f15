"""FMUs the tests make: the C FMUs of tests/c (one source file compiled into a shared library with
-Wall -Werror, packed with its model description into the folder FMI 2.0 or 3.0 names for this
platform), and copies of an FMU with its model description edited."""
import pathlib
import subprocess
import zipfile

C = pathlib.Path(__file__).parent / "c"


def build_library(source, folder, name):
    """tests/c/`source` as `folder`/`name`.so."""
    lib = pathlib.Path(folder) / f"{name}.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O1", "-Wall", "-Werror", "-o", str(lib), str(C / source), "-lm"],
                   check=True)
    return lib


def pack(library, xml, folder, name, fmi_version="3.0"):
    """An FMU `folder`/`name`.fmu of `xml` and the library, its binary named `name`."""
    platform = "x86_64-linux" if fmi_version == "3.0" else "linux64"
    fmu = pathlib.Path(folder) / f"{name}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", xml)
        z.write(library, f"binaries/{platform}/{name}.so")
    return fmu


def build_fmu(source, xml, folder, name, fmi_version="3.0"):
    """tests/c/`source` and `xml` as `folder`/`name`.fmu."""
    return pack(build_library(source, folder, name), xml, folder, name, fmi_version)


def with_description(source, fmu, edit):
    """A copy of `source` at `fmu` whose modelDescription.xml is `edit(text)`; the edit must change it."""
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(fmu, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                edited = edit(text)
                assert edited != text, "the edit changed nothing"
                data = edited.encode()
            dst.writestr(item, data)
    return fmu


BURNER_XML = """<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Burner" guid="{burner}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Burner" canHandleVariableCommunicationStepSize="true"
                canBeInstantiatedOnlyOncePerProcess="ONCE"/>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" causality="output" variability="continuous"><Real/>
      </ScalarVariable>
    <ScalarVariable name="u" valueReference="1" causality="input" variability="continuous"><Real start="0"/>
      </ScalarVariable>
    <ScalarVariable name="work" valueReference="2" causality="parameter" variability="fixed">
      <Integer start="20000"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed"><Real start="1"/>
      </ScalarVariable>
    <ScalarVariable name="z" valueReference="4" causality="output" variability="continuous"><Real/>
      </ScalarVariable>
    <ScalarVariable name="g" valueReference="5" causality="parameter" variability="fixed"><Real start="2"/>
      </ScalarVariable>
    <ScalarVariable name="main" valueReference="6" causality="local" variability="discrete"><Real/>
      </ScalarVariable>
    <ScalarVariable name="peers" valueReference="7" causality="local" variability="discrete"><Real/>
      </ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs>
    <Unknown index="1" dependencies=""/><Unknown index="5" dependencies="2"/>
  </Outputs></ModelStructure>
</fmiModelDescription>"""


def burner_fmu(folder, once=False):
    """tests/c/burner.c (compute-bound, and failing any call from a thread other than its instance's) as
    `folder`/Burner.fmu; `once`: it says canBeInstantiatedOnlyOncePerProcess."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    xml = BURNER_XML.replace("ONCE", "true" if once else "false")
    if once:
        xml = xml.replace("{burner}", "{burner-once}")
    return build_fmu("burner.c", xml, folder, "Burner", fmi_version="2.0")


def _two_mass_xml(kind, state):
    """The model description of tests/c/two_mass.c's `kind` ("Mass" or "Spring")."""
    variables = {
        "Mass": [("F", 0, "input", "continuous", "0"), ("v", 1, "output", "continuous", None),
                 ("x", 2, "output", "continuous", None), ("m", 3, "parameter", "fixed", "1"),
                 ("x0", 4, "parameter", "fixed", "0"), ("v0", 5, "parameter", "fixed", "0"),
                 ("energy", 6, "output", "continuous", None)],
        "Spring": [("v1", 0, "input", "continuous", "0"), ("v2", 1, "input", "continuous", "0"),
                   ("F1", 2, "output", "continuous", None), ("F2", 3, "output", "continuous", None),
                   ("s", 4, "output", "continuous", None), ("k", 5, "parameter", "fixed", "1"),
                   ("energy", 6, "output", "continuous", None), ("s0", 7, "parameter", "fixed", "0")],
    }[kind]
    start_of = {n: "" if start is None else f' start="{start}"' for n, _, _, _, start in variables}
    rows = "\n".join(
        f'    <ScalarVariable name="{n}" valueReference="{vr}" causality="{c}" variability="{v}">'
        f'<Real{start_of[n]}/></ScalarVariable>'
        for n, vr, c, v, _ in variables)
    outputs = [i + 1 for i, (_, _, c, _, _) in enumerate(variables) if c == "output"]
    unknowns = "".join(f'<Unknown index="{i}" dependencies=""/>' for i in outputs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{kind}" guid="{{{kind.lower()}}}" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="{kind}" canHandleVariableCommunicationStepSize="true"
                canGetAndSetFMUstate="{"true" if state else "false"}"/>
  <ModelVariables>
{rows}
  </ModelVariables>
  <ModelStructure><Outputs>{unknowns}</Outputs></ModelStructure>
</fmiModelDescription>"""


def two_mass_fmus(folder, state=True):
    """tests/c/two_mass.c as `folder`/Mass.fmu and `folder`/Spring.fmu (the FMU state functions work;
    `state`: the models say canGetAndSetFMUstate)."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return tuple(build_fmu("two_mass.c", _two_mass_xml(kind, state), folder, kind, fmi_version="2.0")
                 for kind in ("Mass", "Spring"))


def two_mass_ssd(path, mass, spring, bonds=True, starts=(("m1.v0", "1"), ("m2.m", "2")), extra=()):
    """An SSD of two masses m1, m2 and the spring s between them, the spring's ends bonded to the
    masses with cosim's power-bond annotation (unless not `bonds`); `extra`: more (name, FMU)
    components, unconnected."""
    annotation = """<ssd:Annotations><ssc:Annotation type="org.sphere-fmu.cosim">
      <cosim:PowerBond xmlns:cosim="urn:sphere-fmu:cosim" name="left">
        <cosim:Side input="m1.F" output="m1.v"/><cosim:Side input="s.v1" output="s.F1"/></cosim:PowerBond>
      <cosim:PowerBond xmlns:cosim="urn:sphere-fmu:cosim" name="right">
        <cosim:Side input="m2.F" output="m2.v"/><cosim:Side input="s.v2" output="s.F2"/></cosim:PowerBond>
    </ssc:Annotation></ssd:Annotations>""" if bonds else ""
    wires = [("m1", "v", "s", "v1"), ("m2", "v", "s", "v2"), ("s", "F1", "m1", "F"), ("s", "F2", "m2", "F")]
    connections = "".join(f'<ssd:Connection startElement="{a}" startConnector="{x}" endElement="{b}" '
                          f'endConnector="{y}"/>' for a, x, b, y in wires)
    parameters = "".join(f'<ssv:Parameter name="{n}"><ssv:Real value="{v}"/></ssv:Parameter>' for n, v in starts)
    pathlib.Path(path).write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" name="TwoMass">
  <ssd:System name="TwoMass">{annotation}
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues><ssv:ParameterSet version="1.0" name="p">
      <ssv:Parameters>{parameters}</ssv:Parameters>
    </ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="m1" source="{mass}"/><ssd:Component name="m2" source="{mass}"/>
      <ssd:Component name="s" source="{spring}"/>{"".join(f'<ssd:Component name="{n}" source="{f}"/>' for n, f in extra)}
    </ssd:Elements>
    <ssd:Connections>{connections}</ssd:Connections>
  </ssd:System>
</ssd:SystemStructureDescription>""")
    return path
