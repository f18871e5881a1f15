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
