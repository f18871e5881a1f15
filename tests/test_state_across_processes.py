"""FMU states serialized in one process restore in another (a fresh dlopen), and both continue
identically; the closed loop reuses its instances through fmi2Reset as FMPy's efficient loop does."""
import json
import subprocess
import sys
import textwrap

from sphere import SCENARIOS, coupled_loop, open_slave

SCRIPT = textwrap.dedent("""
    import json, math, pathlib, sys
    sys.path.insert(0, {tests!r})
    from sphere import open_slave
    mode, fmu, blob_path, workdir = sys.argv[1:5]
    fmu_, vr = open_slave(fmu, pathlib.Path(workdir), "SphereController", mode)
    names = ["x", "y", "psi", "beta"]
    def drive(k0, n):
        out = []
        for k in range(k0, k0 + n):
            t = k * 0.01
            fmu_.setReal([vr[v] for v in names], [2.5 - 0.01 * k, 0.02 * k, math.pi + 0.3, 0.001 * k])
            out.append(fmu_.getReal([vr["motor1_speed"], vr["motor2_speed"], vr["position_error"]]))
            fmu_.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
        return out
    if mode == "save":
        fmu_.setReal([vr["noise_sigma"]], [0.1])
        fmu_.setupExperiment(startTime=0.0)
        fmu_.enterInitializationMode()
        fmu_.exitInitializationMode()
        drive(0, 200)
        state = fmu_.getFMUstate()
        pathlib.Path(blob_path).write_bytes(bytes(fmu_.serializeFMUstate(state)))
        print(json.dumps(drive(200, 300)))
    else:
        state = fmu_.deSerializeFMUstate(pathlib.Path(blob_path).read_bytes())
        fmu_.setFMUstate(state)
        print(json.dumps(drive(200, 300)))
""")


def test_serialized_state_restores_in_another_process(controller_fmu, tmp_path):
    script = tmp_path / "state.py"
    script.write_text(SCRIPT.format(tests=str(__import__("pathlib").Path(__file__).parent)))
    blob = tmp_path / "state.bin"

    def run(mode):
        out = subprocess.run([sys.executable, str(script), mode, controller_fmu, str(blob), str(tmp_path)],
                             capture_output=True, text=True, check=True).stdout
        return json.loads(out.strip().splitlines()[-1])

    saved = run("save")
    assert blob.stat().st_size > 0
    restored = run("load")
    assert restored == saved, "bit-identical continuation, noise included"


def fnv1a(data: bytes) -> int:
    """The blobs' checksum (FNV-1a, 64 bit), to forge blobs that pass it."""
    h = 0xCBF29CE484222325
    for b in data:
        h = ((h ^ b) * 0x100000001B3) & 0xFFFFFFFFFFFFFFFF
    return h


def resealed(body: bytes) -> bytes:
    return body + fnv1a(body).to_bytes(8, "little")


def test_bad_state_blobs_are_refused_in_another_process(plant_fmu, controller_fmu, tmp_path):
    """Blobs from another dlopen: corrupted, truncated, another format version and another FMU's
    state (both with a valid checksum) are each refused with fmi2Error and a message naming why."""
    from fmpy.fmi1 import FMICallException
    import pytest

    def started(path, identifier, name, messages):
        fmu, _ = open_slave(path, tmp_path, identifier, name, messages)
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        return fmu

    messages = []
    fmu = started(controller_fmu, "SphereController", "victim", messages)
    plant = started(plant_fmu, "SpherePlant", "donor", None)
    good = bytes(fmu.serializeFMUstate(fmu.getFMUstate()))
    corrupted = bytearray(good)
    corrupted[len(good) // 2] ^= 0xFF
    version = int.from_bytes(good[8:12], "little")
    other_version = resealed(good[:8] + (version + 1).to_bytes(4, "little") + good[12:-8])
    other_fmu = bytes(plant.serializeFMUstate(plant.getFMUstate()))
    cases = [(bytes(corrupted), "checksum mismatch"), (good[:10], "bad tag"),
             (good[:-3], "checksum mismatch"), (other_version, f"state format version {version + 1}"),
             (other_fmu, "belongs to another FMU")]
    for blob, reason in cases:
        messages.clear()
        with pytest.raises(FMICallException):
            fmu.deSerializeFMUstate(blob)
        assert any(reason in m for _, _, m in messages), (reason, messages)
    # The instance is still usable: the good blob restores.
    fmu.setFMUstate(fmu.deSerializeFMUstate(good))
    fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.01)
    for f in (fmu, plant):
        f.terminate()
        f.freeInstance()


def test_reset_reuses_instances_for_several_runs(plant_fmu, controller_fmu, tmp_path):
    """Two scenarios, then the first again, on one pair of instances reset between runs: each run
    equals a run on fresh instances."""
    from sphere import set_start
    plant, pvr = open_slave(plant_fmu, tmp_path, "SpherePlant", "plant-reused")
    ctrl, cvr = open_slave(controller_fmu, tmp_path, "SphereController", "ctrl-reused")
    measured, motors = ["x", "y", "psi", "beta"], ["motor1_speed", "motor2_speed"]

    def run(name, stop):
        spec = SCENARIOS[name]
        for fmu in (plant, ctrl):
            fmu.reset()
        set_start(plant, plant_fmu, spec["plant"])
        set_start(ctrl, controller_fmu, dict(spec["controller"], noise_sigma=0.0, noise_seed=1))
        for fmu in (plant, ctrl):
            fmu.setupExperiment(startTime=0.0)
            fmu.enterInitializationMode()
            fmu.exitInitializationMode()
        rows = []
        n = round(stop / 0.01)
        for k in range(n + 1):
            t = k * 0.01
            ctrl.setReal([cvr[v] for v in measured], plant.getReal([pvr[v] for v in measured]))
            u = ctrl.getReal([cvr[v] for v in motors])
            rows.append((t, ctrl.getReal([cvr["position_error"]])[0], *u))
            if k == n:
                break
            plant.setReal([pvr[v] for v in motors], u)
            ctrl.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
            plant.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
        return rows

    line = run("line", 120.0)
    circle = run("circle", 300.0)
    again = run("line", 120.0)
    assert again == line
    assert line == coupled_loop(plant_fmu, controller_fmu, tmp_path, "line")
    assert circle == coupled_loop(plant_fmu, controller_fmu, tmp_path, "circle")
    for fmu in (plant, ctrl):
        fmu.terminate()
        fmu.freeInstance()
