#!/usr/bin/env python3
"""Systems of N instances, for the scale tests and benchmarks: an SSD with the FMUs it uses copied beside
it (one file per FMU, however many instances).

  chain N:       N Reference Feedthrough FMUs (FMI 2.0 CS), each one's Float64_continuous_output to
                 the next one's Float64_continuous_input
  dahlquist N:   N independent Reference Dahlquist FMUs (FMI 2.0 CS), each its own k
  sphere N:      N/2 copies of target/fmu/SphereRobot.ssp's plant and controller, each pair coupled
                 as in SphereRobot.ssp, with its own start position

Usage: python3 scripts/systems.py KIND N OUT.ssd [--fmus FOLDER]
(FOLDER holds Feedthrough.fmu and Dahlquist.fmu: testdata's reference-fmus by default)."""
import argparse
import pathlib
import shutil
import sys
import xml.etree.ElementTree as ET
import zipfile

ROOT = pathlib.Path(__file__).resolve().parent.parent
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}
for prefix, uri in NS.items():
    ET.register_namespace(prefix, uri)


def q(tag):
    prefix, name = tag.split(":")
    return f"{{{NS[prefix]}}}{name}"


def component(name, source, starts=(), connectors=()):
    """A component with its connectors (name, kind) declared, as libcosim needs, all Real here."""
    c = ET.Element(q("ssd:Component"), name=name, source=source)
    if connectors:
        declared = ET.SubElement(c, q("ssd:Connectors"))
        for connector, kind in connectors:
            ET.SubElement(ET.SubElement(declared, q("ssd:Connector"), name=connector, kind=kind), q("ssc:Real"))
    if starts:
        values = ET.SubElement(ET.SubElement(ET.SubElement(c, q("ssd:ParameterBindings")), q("ssd:ParameterBinding")),
                               q("ssd:ParameterValues"))
        parameters = ET.SubElement(ET.SubElement(values, q("ssv:ParameterSet"), version="1.0", name=name),
                                   q("ssv:Parameters"))
        for variable, kind, value in starts:
            ET.SubElement(ET.SubElement(parameters, q("ssv:Parameter"), name=variable), q(f"ssv:{kind}"),
                          value=repr(value))
    return c


def connection(a, output, b, input_):
    return ET.Element(q("ssd:Connection"), startElement=a, startConnector=output, endElement=b, endConnector=input_)


def write(out, name, components, connections):
    root = ET.Element(q("ssd:SystemStructureDescription"), version="1.0", name=name)
    system = ET.SubElement(root, q("ssd:System"), name=name)
    ET.SubElement(system, q("ssd:Elements")).extend(components)
    ET.SubElement(system, q("ssd:Connections")).extend(connections)
    ET.ElementTree(root).write(out, encoding="UTF-8", xml_declaration=True)
    return out


def chain(n, out, fmus):
    shutil.copy(fmus / "Feedthrough.fmu", out.parent / "Feedthrough.fmu")
    names = [f"f{i}" for i in range(n)]
    ports = [("Float64_continuous_input", "input"), ("Float64_continuous_output", "output")]
    components = [component(names[0], "Feedthrough.fmu", [("Float64_continuous_input", "Real", 1.0)], ports)]
    components += [component(x, "Feedthrough.fmu", connectors=ports) for x in names[1:]]
    return write(out, f"chain{n}", components,
                 [connection(a, "Float64_continuous_output", b, "Float64_continuous_input")
                  for a, b in zip(names, names[1:])])


def dahlquist(n, out, fmus):
    shutil.copy(fmus / "Dahlquist.fmu", out.parent / "Dahlquist.fmu")
    return write(out, f"dahlquist{n}", [component(f"d{i}", "Dahlquist.fmu", [("k", "Real", 1.0 + i / n)])
                                        for i in range(n)], [])


def sphere(n, out, _fmus):
    if n % 2:
        sys.exit("sphere: N must be even (plant and controller pairs)")
    with zipfile.ZipFile(ROOT / "target/fmu/SphereRobot.ssp") as z:
        pair = ET.fromstring(z.read("SystemStructure.ssd"))
        for fmu in ("SpherePlant.fmu", "SphereController.fmu"):
            (out.parent / fmu).write_bytes(z.read(f"resources/{fmu}"))
    originals = pair.findall(".//ssd:Component", NS)
    links = pair.findall(".//ssd:Connection", NS)
    components, connections = [], []
    for i in range(n // 2):
        for c in originals:
            copy = ET.fromstring(ET.tostring(c))
            copy.set("name", f"{c.get('name')}{i}")
            copy.set("source", c.get("source").removeprefix("resources/"))
            # Each pair starts elsewhere on the plane.
            for p in copy.iter(q("ssv:Parameter")):
                if p.get("name") == "x0":
                    p[0].set("value", repr(float(p[0].get("value")) + i * 0.01))
            components.append(copy)
        for k in links:
            connections.append(connection(f"{k.get('startElement')}{i}", k.get("startConnector"),
                                          f"{k.get('endElement')}{i}", k.get("endConnector")))
    return write(out, f"sphere{n}", components, connections)


KINDS = {"chain": chain, "dahlquist": dahlquist, "sphere": sphere}


def reference_fmus():
    """The folder of the Reference FMUs 2.0, found as the tests find them."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import testdata
    found, why = testdata.locate("reference-fmus/Feedthrough.fmu")["reference-fmus/Feedthrough.fmu"]
    if found is None:
        sys.exit(why)
    return pathlib.Path(found).parent


def make(kind, n, out, fmus=None):
    """System `kind` of `n` instances at `out` (an .ssd; its folder gets the FMUs)."""
    out = pathlib.Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if fmus is None and kind != "sphere":
        fmus = reference_fmus()
    return KINDS[kind](n, out, pathlib.Path(fmus) if fmus else None)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("kind", choices=KINDS)
    parser.add_argument("n", type=int)
    parser.add_argument("out", type=pathlib.Path)
    parser.add_argument("--fmus", type=pathlib.Path)
    args = parser.parse_args()
    print(make(args.kind, args.n, args.out, args.fmus))
