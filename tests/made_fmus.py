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
