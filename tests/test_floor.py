"""The benchmark floor stays honest: the C master of cosim/benches/c_loop.c makes cosim's calls (it
ends on cosim's values bit for bit), and the C FMUs of cosim/benches/c_fmus/ are the same model as
ours (within 1e-9 after the 300 s circle), in FMI 2.0 and in FMI 3.0. scripts/bench_floor.py times
them; this checks them."""
import subprocess
import sys

from conftest import ROOT


def test_the_c_floor_computes_what_cosim_and_our_fmus_compute(cosim, plant_fmu, controller_fmu, plant3_fmu,
                                                              controller3_fmu):
    out = subprocess.run([sys.executable, str(ROOT / "scripts/bench_floor.py"), "--check-only"],
                         capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    for version in ("FMI 2.0", "FMI 3.0"):
        assert f"{version}: the C loop ends on cosim's values bit for bit" in out.stdout, out.stdout
