"""The contract travels with the code: the README and each FMU's documentation describe the model
without pointing outside what the user holds."""
import re
import zipfile

from conftest import ROOT

SECTIONS = {
    "SpherePlant": ["Frames", "J(p)", "beta_max", "Timing", "Variables", "win64", "linux64"],
    "SphereController": ["Vs_dot", "G^+", "References", "Timing", "Checks", "Variables", "win64", "linux64"],
}


def test_each_fmu_documents_its_model(plant_fmu, controller_fmu):
    for fmu in (plant_fmu, controller_fmu):
        with zipfile.ZipFile(fmu) as z:
            html = z.read("documentation/index.html").decode()
            md = z.read("modelDescription.xml").decode()
        name = re.search(r'modelName="([^"]+)"', md).group(1)
        for needle in SECTIONS[name]:
            assert needle in html, f"{name}: documentation/index.html lacks {needle}"
        # Every variable of the model description is in the documentation's table.
        for variable in re.findall(r'<ScalarVariable name="([^"]+)"', md):
            assert f"<code>{variable}</code>" in html, f"{name}: {variable} undocumented"


def test_readme_is_a_front_page_that_holds_the_model_and_points_nowhere_outside():
    readme = (ROOT / "README.md").read_text()
    assert len(readme.splitlines()) <= 250, "README.md is the front page: the manual is docs/book"
    for heading in ["## The model", "### Frames and configuration", "### Kinematics (SpherePlant)",
                    "### Controller (SphereController)", "### Experiments and metrics"]:
        assert heading in readme
    assert "SPEC" not in readme
    # The book shows the parts of the README it includes (one text, two places).
    for marker in ["<!-- model:start -->", "<!-- model:end -->", "<!-- results:start -->", "<!-- results:end -->"]:
        assert marker in readme, marker
    assert (ROOT / "docs" / "book" / "platforms.md").exists()
    # Links and paths stay inside the repository.
    for target in re.findall(r"\]\(([^)]+)\)", readme) + re.findall(r"`(\.\./[^`]+)`", readme):
        assert not target.startswith("../"), target
        if not target.startswith("#") and "://" not in target:
            assert (ROOT / target.split("#")[0]).exists(), target
