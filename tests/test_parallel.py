"""Parallel stepping (`--threads N`): the CSV is byte for byte the one of `--threads 1` for every N,
on a Jacobi ring, on a Gauss-Seidel system of two independent branches and on an algebraic loop whose
members sit on different threads; every instance is called only from the thread that instantiated it,
never twice at once (tests/c/burner.c fails a call that breaks either rule); an FMU that allows one
instance per process steps on the master's thread; systems of a thousand instances load and run."""
import pathlib
import subprocess
import sys

import pytest
from made_fmus import burner_fmu
from test_model_exchange import write_ssd
from thirdparty_data import thirdparty

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import systems  # noqa: E402


@pytest.fixture(scope="module")
def burners(tmp_path_factory):
    """tests/c/burner.c as an FMU that may be instantiated many times, and as one allowed once."""
    folder = tmp_path_factory.mktemp("burner")
    return burner_fmu(folder), burner_fmu(folder / "once", once=True)


def connect(pairs):
    return "".join(f'<ssd:Connection startElement="{a}" startConnector="{o}" endElement="{b}" endConnector="{i}"/>'
                   for a, o, b, i in pairs)


def burner(fmu, name, k, work=500, g=None):
    starts = {"k": ("Real", k), "work": ("Integer", work)}
    if g is not None:
        starts["g"] = ("Real", g)
    return (name, fmu, None, starts)


def cosim_csv(cosim, system, out, *extra):
    p = subprocess.run([cosim, "-q", "run", str(system), "--out", str(out), *map(str, extra)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    return out.read_bytes()


def same_for_every_thread_count(cosim, system, tmp_path, *extra, counts=(1, 2, 3, 8)):
    runs = {n: cosim_csv(cosim, system, tmp_path / f"threads{n}.csv", "--threads", n, *extra) for n in counts}
    for n, csv in runs.items():
        assert csv == runs[1], f"--threads {n} wrote another CSV than --threads 1"
    return runs[1].decode()


def test_a_jacobi_ring_of_eight_writes_the_same_csv_on_1_2_3_and_8_threads(cosim, burners, tmp_path):
    many, _ = burners
    names = [f"b{i}" for i in range(8)]
    ssd = write_ssd(tmp_path / "ring.ssd", [burner(many, n, 1 + i / 10) for i, n in enumerate(names)],
                    connect((a, "y", b, "u") for a, b in zip(names, names[1:] + names[:1])))
    text = same_for_every_thread_count(cosim, ssd, tmp_path, "--jacobi", "--stop", "0.5", "--step", "0.01")
    assert len(text.splitlines()) == 52


def test_two_gauss_seidel_branches_write_the_same_csv_on_1_2_3_and_8_threads(cosim, burners, tmp_path):
    """a0 -> a1 -> a2 -> a3 and c0 -> c1 -> c2 -> c3 through the feedthrough output z, interleaved in
    the system's order, so that threads share both branches out between them."""
    many, _ = burners
    a, c = [f"a{i}" for i in range(4)], [f"c{i}" for i in range(4)]
    components = [burner(many, n, 1 + i / 7, g=0.5) for i, n in enumerate(x for pair in zip(a, c) for x in pair)]
    ssd = write_ssd(tmp_path / "branches.ssd", components,
                    connect([(x, "z", y, "u") for x, y in zip(a, a[1:])] + [(x, "z", y, "u") for x, y in zip(c, c[1:])]
                            + [("a3", "y", "c0", "u")]))
    text = same_for_every_thread_count(cosim, ssd, tmp_path, "--stop", "0.5", "--step", "0.01")
    assert len(text.splitlines()) == 52


def test_an_algebraic_loop_across_threads_writes_the_same_csv(cosim, burners, tmp_path):
    """l0 and l3 feed each other through z (an algebraic loop), l1 and l2 between them in the order: on
    two threads the loop's members sit on different ones."""
    many, _ = burners
    ssd = write_ssd(tmp_path / "loop.ssd", [burner(many, f"l{i}", 1 + i / 3, g=0.25) for i in range(4)],
                    connect([("l0", "z", "l3", "u"), ("l3", "z", "l0", "u"), ("l1", "y", "l2", "u")]))
    same_for_every_thread_count(cosim, ssd, tmp_path, "--stop", "0.3", "--step", "0.01", counts=(1, 2, 4))


def test_model_exchange_fmus_integrate_on_their_threads_with_the_same_csv(cosim, tmp_path):
    """Four Reference VanDerPol FMUs through Model Exchange: each one's solver runs on its thread."""
    fmu = thirdparty("reference-fmus/VanDerPol.fmu")
    ssd = write_ssd(tmp_path / "me.ssd", [(f"v{i}", fmu, "ModelExchange", {"mu": ("Real", 1 + i / 2)})
                                          for i in range(4)])
    same_for_every_thread_count(cosim, ssd, tmp_path, "--stop", "2", "--step", "0.1", counts=(1, 2, 4))


def test_isolated_instances_write_the_in_process_csv_on_every_thread_count(cosim, burners, tmp_path):
    """Worker processes step at once whatever the threads; the exchange and the CSV stay the same."""
    many, _ = burners
    names = [f"w{i}" for i in range(4)]
    ssd = write_ssd(tmp_path / "iso.ssd", [burner(many, n, 1 + i / 5) for i, n in enumerate(names)],
                    connect((a, "y", b, "u") for a, b in zip(names, names[1:] + names[:1])))
    here = cosim_csv(cosim, ssd, tmp_path / "here.csv", "--jacobi", "--stop", "0.1", "--step", "0.01")
    for threads in (1, 2):
        assert cosim_csv(cosim, ssd, tmp_path / f"iso{threads}.csv", "--jacobi", "--stop", "0.1", "--step", "0.01",
                         "--threads", threads, "--isolate", "w1,w2") == here


def test_a_system_that_fails_after_loading_frees_each_instance_on_its_thread(cosim, burners, tmp_path):
    """A connection to a variable the FMU lacks fails after the instances exist: they are freed on
    their own threads (burner.c aborts the process otherwise), and the message is cosim's."""
    many, _ = burners
    ssd = write_ssd(tmp_path / "bad.ssd", [burner(many, f"b{i}", 1.0) for i in range(4)],
                    connect([("b0", "y", "b3", "nothing")]))
    p = subprocess.run([cosim, "run", str(ssd), "--stop", "0.1", "--threads", "4"], capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 1 and "nothing" in p.stderr, (p.returncode, p.stderr)


def column(text, name):
    """The values of column `name` of a CSV text."""
    rows = [r.split(",") for r in text.splitlines()]
    i = rows[0].index(name)
    return [float(r[i]) for r in rows[1:]]


def test_an_fmu_allowed_once_per_process_steps_on_the_masters_thread(cosim, burners, tmp_path):
    """`main` (a local variable, recorded on request) says where each instance stepped."""
    many, once = burners
    components = [burner(many, "b0", 1.0), burner(once, "solo", 1.5), burner(many, "b2", 2.0),
                  burner(many, "b3", 2.5)]
    ssd = write_ssd(tmp_path / "once.ssd", components, connect([("b0", "y", "solo", "u")]))
    same_for_every_thread_count(cosim, ssd, tmp_path, "--stop", "0.1", "--step", "0.01", counts=(1, 4))
    text = cosim_csv(cosim, ssd, tmp_path / "where.csv", "--threads", 4, "--stop", "0.1", "--step", "0.01",
                     "--record", "solo.main,b2.main,b3.main").decode()
    assert set(column(text, "solo.main")[1:]) == {1.0}
    assert set(column(text, "b2.main")[1:]) == set(column(text, "b3.main")[1:]) == {0.0}


def test_instances_step_on_threads_of_their_own_and_by_default_on_one_for_two_fmus(cosim, burners, tmp_path):
    many, _ = burners
    ssd = write_ssd(tmp_path / "pair.ssd", [burner(many, "p", 1.0), burner(many, "q", 2.0)],
                    connect([("p", "y", "q", "u")]))
    main = {}
    for threads in (None, 2):
        extra = ["--threads", threads] if threads else []
        text = cosim_csv(cosim, ssd, tmp_path / f"pair{threads}.csv", "--stop", "0.05", "--step", "0.01",
                         "--record", "q.main", *extra)
        main[threads] = column(text.decode(), "q.main")[1:]
    assert set(main[None]) == {1.0}, "two FMUs by default: both on the master's thread"
    assert set(main[2]) == {0.0}, "--threads 2: the second FMU on a thread of its own"


def test_a_thousand_instances_of_our_fmus_load_and_run_and_the_first_pair_is_sphere_robot(cosim, tmp_path):
    """500 plant and controller pairs (scripts/systems.py), on the default threads; pair 0 starts where
    SphereRobot.ssp does and must give its numbers bit for bit."""
    ssd = systems.make("sphere", 1000, tmp_path / "sphere" / "sphere.ssd")
    text = cosim_csv(cosim, ssd, tmp_path / "thousand.csv", "--stop", "0.05", "--step", "0.01").decode()
    alone = cosim_csv(cosim, ROOT / "target/fmu/SphereRobot.ssp", tmp_path / "alone.csv", "--stop", "0.05",
                      "--step", "0.01").decode()
    per_pair = len(alone.splitlines()[0].split(",")) - 1
    assert len(text.splitlines()) == 7 and len(text.splitlines()[0].split(",")) == 1 + 500 * per_pair
    for name in ("plant.x", "plant.psi", "controller.motor1_speed"):
        instance, variable = name.split(".")
        assert column(text, f"{instance}0.{variable}") == column(alone, name)


def test_a_chain_of_a_thousand_feedthrough_fmus_on_every_thread_count(cosim, tmp_path):
    folder = pathlib.Path(thirdparty("reference-fmus/Feedthrough.fmu")).parent
    ssd = systems.make("chain", 1000, tmp_path / "chain" / "chain.ssd", folder)
    text = same_for_every_thread_count(cosim, ssd, tmp_path, "--jacobi", "--stop", "0.03", "--step", "0.01",
                                       "--record", "f0.Float64_continuous_output,f999.Float64_continuous_output",
                                       counts=(1, 2))
    # Jacobi: the value crosses one FMU per communication step.
    assert column(text, "f0.Float64_continuous_output") == [1.0] * 4
    assert column(text, "f999.Float64_continuous_output") == [0.0] * 4
    gauss_seidel = cosim_csv(cosim, ssd, tmp_path / "gs.csv", "--stop", "0.03", "--step", "0.01", "--record",
                             "f999.Float64_continuous_output").decode()
    assert column(gauss_seidel, "f999.Float64_continuous_output") == [1.0] * 4
