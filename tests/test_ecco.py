"""ECCO and OSP configurations (issue 33): the step set by the power bonds' energy residual, on a
two-mass system of tests/c whose energy exchange per step is known exactly; rollback from saved FMU
states and its refusal for FMUs without; clock ticks kept under variable steps; the OSP reader end to
end (variable groups, every initial value type); and the comparison with libcosim on the OSP
quarter truck."""
import csv
import json
import pathlib
import subprocess

import numpy as np
import pytest
import sphere_cosim
from made_fmus import build_fmu, two_mass_fmus, two_mass_ssd
from test_clocked import TICKER_XML, ticker_ticks
from thirdparty_data import thirdparty

ENERGIES = ["m1.energy", "m2.energy", "s.energy"]


@pytest.fixture(scope="module")
def masses(tmp_path_factory):
    folder = tmp_path_factory.mktemp("two-mass")
    mass, spring = two_mass_fmus(folder)
    return folder, mass, spring


@pytest.fixture(scope="module")
def two_mass(masses):
    folder, mass, spring = masses
    return str(two_mass_ssd(folder / "TwoMass.ssd", mass, spring))


def run(cosim, system, out, *flags):
    """`cosim run`; its report (stdout) and messages (stderr) as one `output`."""
    p = subprocess.run([cosim, "run", str(system), "--out", str(out), *flags], capture_output=True, text=True)
    p.output = p.stdout + p.stderr
    return p


def rows_of(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], np.array([[float(v) for v in r] for r in rows[1:]])


def drift(header, data):
    energy = sum(data[:, header.index(n)] for n in ENERGIES)
    return abs(energy[-1] - energy[0])


def test_each_recorded_point_is_a_step_taken_and_the_energy_exchanged_in_it_is_exact(cosim, two_mass, tmp_path):
    """Each mass integrates its step exactly for the force held over it, so the kinetic energy it
    gains from one recorded point to the next is that force times the distance moved: exactly, only
    where the rows are the communication points ECCO actually took, with the inputs of each."""
    out = tmp_path / "ecco.csv"
    p = run(cosim, two_mass, out, "--stop", "5", "--step", "0.05", "--algorithm", "ecco", "--jacobi",
            "--ecco-tolerance", "1e-4", "--ecco-min-step", "1e-3", "--ecco-max-step", "0.2",
            "--record", ",".join(ENERGIES + ["s.F1", "m1.x", "s.F2", "m2.x"]))
    assert p.returncode == 0, p.stderr
    header, data = rows_of(out)
    t = data[:, 0]
    h = np.diff(t)
    assert t[0] == 0.0 and t[-1] == 5.0 and (h > 0).all()
    # The step varies, within its bounds (the last one is cut to end at the stop time).
    assert h[:-1].min() >= 1e-3 - 1e-15 and h.max() <= 0.2 + 1e-15 and h.max() > 1.5 * h[:-1].min()
    for m, f in (("m1", "s.F1"), ("m2", "s.F2")):
        # Jacobi: the force a mass holds over a step is the spring's output at its start.
        kinetic = data[:, header.index(f"{m}.energy")]
        force, x = data[:, header.index(f)], data[:, header.index(f"{m}.x")]
        work = force[:-1] * np.diff(x)
        assert np.abs(np.diff(kinetic) - work).max() < 1e-12, m
    steps = len(t) - 1
    assert f"ECCO: {steps} steps of" in p.output, p.output


def test_a_tighter_tolerance_takes_more_steps_and_loses_less_energy(cosim, two_mass, tmp_path):
    """The coupling loses (or gains) energy at the bonds; the tolerance bounds what a step may:
    ten times tighter, the drift of the total energy (0.5 J at the start) falls and the steps rise."""
    results = []
    for tol in ("1e-2", "1e-3", "1e-4"):
        out = tmp_path / f"e{tol}.csv"
        p = run(cosim, two_mass, out, "--stop", "10", "--step", "0.01", "--algorithm", "ecco",
                "--ecco-tolerance", tol, "--ecco-min-step", "1e-4", "--ecco-max-step", "0.5", "--record",
                ",".join(ENERGIES))
        assert p.returncode == 0, p.stderr
        header, data = rows_of(out)
        results.append((len(data) - 1, drift(header, data)))
    steps, drifts = zip(*results)
    assert steps[0] < steps[1] < steps[2], results
    assert drifts[0] > 2 * drifts[1] > 4 * drifts[2], results
    assert drifts[2] < 0.15, results


def test_without_power_bonds_ecco_is_refused(cosim, masses, tmp_path):
    folder, mass, spring = masses
    ssd = two_mass_ssd(tmp_path / "nobonds.ssd", mass, spring, bonds=False)
    p = run(cosim, ssd, tmp_path / "x.csv", "--stop", "1", "--algorithm", "ecco")
    assert p.returncode == 1
    assert "ECCO steps by the energy its power bonds exchange, and the system has none" in p.stderr, p.stderr


def test_rollback_takes_a_step_above_the_tolerance_again_from_the_saved_states(cosim, two_mass, tmp_path):
    """A first step of 0.5 s is far above the tolerance: without rollback it stands (as libcosim
    keeps every step) and the energy it lost stays lost; with rollback it is taken again, smaller,
    from the FMU states saved before it."""
    results = {}
    for flags in ((), ("--rollback",)):
        out = tmp_path / f"r{len(flags)}.csv"
        p = run(cosim, two_mass, out, "--stop", "10", "--step", "0.5", "--algorithm", "ecco",
                "--ecco-tolerance", "1e-3", "--ecco-min-step", "1e-3", "--record", ",".join(ENERGIES), *flags)
        assert p.returncode == 0, p.stderr
        header, data = rows_of(out)
        retries = int(p.output.split(" taken again")[0].rsplit(" ", 1)[1])
        results[bool(flags)] = (data[1, 0], drift(header, data), retries)
    assert results[False][0] == 0.5 and results[False][2] == 0
    assert results[True][0] < 0.1 and results[True][2] >= 1
    assert results[True][1] < 0.7 * results[False][1], results


def test_rollback_names_the_fmus_that_cannot_set_their_state_back(cosim, tmp_path):
    mass, spring = two_mass_fmus(tmp_path / "stateless", state=False)
    ssd = two_mass_ssd(tmp_path / "stateless.ssd", mass, spring)
    p = run(cosim, ssd, tmp_path / "x.csv", "--stop", "1", "--algorithm", "ecco", "--rollback")
    assert p.returncode == 1
    assert "--rollback sets the FMUs back to their state before a step, and m1 (Mass), m2 (Mass), s (Spring) " \
           "cannot" in p.stderr, p.stderr
    p = run(cosim, ssd, tmp_path / "x.csv", "--stop", "1", "--rollback")
    assert p.returncode == 1 and "--rollback applies to ECCO's steps" in p.stderr, p.stderr


@pytest.mark.parametrize("interface", ["me", "cs"])
def test_every_clock_tick_is_taken_under_ecco(cosim, masses, tmp_path, interface):
    """A clocked FMU beside the bonded ones: ECCO's steps end anywhere, and every tick inside one
    is still an exchange point of its own, so each count and time stamp is that of the ticks so far
    at every recorded point (as under fixed step: test_clocked)."""
    folder, mass, spring = masses
    ticker = build_fmu("ticker.c", TICKER_XML, tmp_path, "Ticker")
    ssd = two_mass_ssd(tmp_path / "ticking.ssd", mass, spring, extra=[("t", ticker)])
    out = tmp_path / "ticks.csv"
    p = run(cosim, ssd, out, "--stop", "2", "--step", "0.05", "--algorithm", "ecco", "--ecco-tolerance", "1e-3",
            "--ecco-min-step", "0.01", "--ecco-max-step", "0.4", "--interface", f"t={interface}")
    assert p.returncode == 0, p.stderr
    header, data = rows_of(out)
    assert len(set(np.round(np.diff(data[:, 0]), 9))) > 3, "the steps vary"
    ticks = ticker_ticks(2.0)
    for name, times in ticks.items():
        count, stamp = header.index(f"t.count_{name}"), header.index(f"t.stamp_{name}")
        for row in data:
            done = [x for x in times if x <= row[0] + 1e-12]
            assert row[count] == len(done), (name, row[0])
            assert row[stamp] == pytest.approx(done[-1] if done else 0.0, abs=1e-12), (name, row[0])


def test_model_exchange_events_are_all_taken_under_ecco(cosim, masses, tmp_path):
    """A Model Exchange FMU beside the bonded ones (the Reference FMUs' BouncingBall): its solver
    finds every bounce inside ECCO's steps as inside fixed ones, to the same heights at the end."""
    folder, mass, spring = masses
    ball = thirdparty("reference-fmus/BouncingBall.fmu")
    ssd = two_mass_ssd(tmp_path / "ball.ssd", mass, spring, extra=[("ball", ball)])
    ends = {}
    for flags in (("--step", "0.05", "--algorithm", "ecco", "--ecco-tolerance", "1e-3"), ("--step", "0.01")):
        out = tmp_path / f"ball{len(flags)}.csv"
        p = run(cosim, ssd, out, "--stop", "3", "--interface", "ball=me", "--record", "ball.h,ball.v", *flags)
        assert p.returncode == 0, p.output
        events = p.output.split(" event iterations")[0].rsplit(" ", 1)[1]
        header, data = rows_of(out)
        ends[flags[-1]] = (int(events), data[-1, 1:], len(data))
    (ecco_events, ecco_end, ecco_rows), (fixed_events, fixed_end, _) = ends["1e-3"], ends["0.01"]
    assert ecco_events == fixed_events > 5
    assert ecco_rows < 301
    assert np.abs(ecco_end - fixed_end).max() < 1e-4, (ecco_end, fixed_end)


MASS_GROUPS = """<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.0" version="1.0">
  <VariableGroups><LinearMechanicalPort name="port">
    <Force name="force"><Variable ref="F"/></Force><LinearVelocity name="velocity"><Variable ref="v"/></LinearVelocity>
  </LinearMechanicalPort></VariableGroups>
</OspModelDescription>"""

SPRING_GROUPS = """<OspModelDescription xmlns="https://open-simulation-platform.com/OspModelDescription/1.0.0" version="1.0">
  <VariableGroups>
    <LinearMechanicalPort name="left"><Force name="f1"><Variable ref="F1"/></Force>
      <LinearVelocity name="v1"><Variable ref="v1"/></LinearVelocity></LinearMechanicalPort>
    <LinearMechanicalPort name="right"><Force name="f2"><Variable ref="F2"/></Force>
      <LinearVelocity name="v2"><Variable ref="v2"/></LinearVelocity></LinearMechanicalPort>
  </VariableGroups>
</OspModelDescription>"""


def osp_two_mass(folder, mass, spring, algorithm="fixedStep"):
    """The two-mass system as an OSP configuration: variable groups connect the spring's ends to the
    masses, power bonds on two plain connections, initial values."""
    (folder / "Mass_OspModelDescription.xml").write_text(MASS_GROUPS)
    (folder / "Spring_OspModelDescription.xml").write_text(SPRING_GROUPS)
    ecco = """<EccoConfiguration><SafetyFactor>0.99</SafetyFactor><StepSize>0.01</StepSize>
      <MinimumStepSize>0.001</MinimumStepSize><MaximumStepSize>0.2</MaximumStepSize>
      <MinimumChangeRate>0.2</MinimumChangeRate><MaximumChangeRate>1.5</MaximumChangeRate>
      <ProportionalGain>0.2</ProportionalGain><IntegralGain>0.15</IntegralGain>
      <RelativeTolerance>1e-4</RelativeTolerance><AbsoluteTolerance>1e-4</AbsoluteTolerance></EccoConfiguration>"""
    config = folder / "OspSystemStructure.xml"
    config.write_text(f"""<?xml version="1.0" encoding="UTF-8"?>
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <StartTime>0</StartTime><EndTime>3</EndTime><BaseStepSize>0.01</BaseStepSize><Algorithm>{algorithm}</Algorithm>
  <Simulators>
    <Simulator name="m1" source="{mass.name}"><InitialValues>
      <InitialValue variable="v0"><Real value="1"/></InitialValue></InitialValues></Simulator>
    <Simulator name="m2" source="{mass.name}"><InitialValues>
      <InitialValue variable="m"><Real value="2"/></InitialValue></InitialValues></Simulator>
    <Simulator name="s" source="{spring.name}"/>
  </Simulators>
  <Connections>
    <VariableGroupConnection><VariableGroup simulator="m1" name="port"/><VariableGroup simulator="s" name="left"/>
    </VariableGroupConnection>
    <VariableConnection powerBond="right"><Variable simulator="m2" name="F" causality="input"/>
      <Variable simulator="s" name="F2" causality="output"/></VariableConnection>
    <VariableConnection powerBond="right"><Variable simulator="s" name="v2" causality="input"/>
      <Variable simulator="m2" name="v" causality="output"/></VariableConnection>
  </Connections>
  {ecco}
</OspSystemStructure>""")
    return config


def test_an_osp_configuration_with_variable_groups_runs_as_its_ssp_twin(cosim, masses, tmp_path):
    """The OSP reader end to end: groups connected member by member, a bond from two connections,
    the initial values, EndTime and the base step; the same numbers as the SSD of the same system
    run Jacobi (libcosim's scheme, which OSP configurations run in)."""
    _, mass, spring = masses
    for f in (mass, spring):
        (tmp_path / f.name).write_bytes(f.read_bytes())
    config = osp_two_mass(tmp_path, tmp_path / mass.name, tmp_path / spring.name)
    p = subprocess.run([cosim, "inspect", str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    for line in ("s.F1 -> m1.F", "m1.v -> s.v1", "s.F2 -> m2.F", "m2.v -> s.v2",
                 "right: m2.F * m2.v <-> s.v2 * s.F2", "algorithm: fixed step, step 0.01 s",
                 "m1.v0 = 1 (OspSystemStructure.xml initial value of m1)"):
        assert line in p.stdout, (line, p.stdout)
    record = ["m1.x", "m2.x", "s.s"]
    ours = sphere_cosim.simulate(str(config), output=record)
    assert ours["time"][-1] == 3.0 and len(ours) == 301
    twin = sphere_cosim.simulate(str(two_mass_ssd(tmp_path / "twin.ssd", mass, spring)), stop_time=3.0,
                                 step_size=0.01, jacobi=True, output=record)
    for name in record:
        assert np.array_equal(ours[name], twin[name]), name
    # The configuration's own ECCO: the algorithm and its settings from the file.
    config = osp_two_mass(tmp_path, tmp_path / mass.name, tmp_path / spring.name, algorithm="ecco")
    p = run(cosim, config, tmp_path / "e.csv")
    assert p.returncode == 0, p.stderr
    assert "tolerances rel 1e-4, abs 1e-4; bounds 1e-3 to 2e-1 s" in p.output, p.output


def test_every_initial_value_type_reaches_the_fmu(cosim, tmp_path):
    """Real, Integer, Boolean and String initial values of an OSP configuration, read back from a
    third-party FMU (the Reference FMUs' Feedthrough)."""
    fmu = thirdparty("reference-fmus/Feedthrough.fmu")
    config = tmp_path / "OspSystemStructure.xml"
    config.write_text(f"""<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
  <BaseStepSize>0.1</BaseStepSize>
  <Simulators><Simulator name="f" source="file://{fmu}"><InitialValues>
    <InitialValue variable="Float64_continuous_input"><Real value="-2.25"/></InitialValue>
    <InitialValue variable="Int32_input"><Integer value="-12"/></InitialValue>
    <InitialValue variable="Boolean_input"><Boolean value="true"/></InitialValue>
    <InitialValue variable="String_input"><String value="set by OSP"/></InitialValue>
  </InitialValues></Simulator></Simulators>
</OspSystemStructure>""")
    out = sphere_cosim.simulate(str(config), stop_time=0.2, output=[
        "f.Float64_continuous_output", "f.Int32_output", "f.Boolean_output", "f.String_output"])
    last = out[-1]
    assert (last["f.Float64_continuous_output"], last["f.Int32_output"], last["f.Boolean_output"],
            last["f.String_output"]) == (-2.25, -12, True, "set by OSP")


# ---- libcosim: ECCO on the quarter truck -----------------------------------------------------------

def libcosim_ecco(tol, min_step, stop=0.5):
    """libcosimpy's ECCO on the truck through its API (the configuration's settings, the bond
    variables observed: libcosim reads them from the observers' caches): every step's time and the
    positions after it."""
    from fmpy import read_model_description
    from libcosimpy.CosimAlgorithm import CosimAlgorithm, EccoParams
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    log_output_level(CosimLogLevel.WARNING)
    params = EccoParams(safety_factor=0.99, step_size=1e-4, min_step_size=min_step, max_step_size=0.01,
                        min_change_rate=0.2, max_change_rate=1.5, abs_tolerance=tol, rel_tolerance=tol,
                        p_gain=0.2, i_gain=0.15)
    algorithm = CosimAlgorithm.create_ecco_algorithm(params)
    execution = CosimExecution.from_algorithm(algorithm)
    index, refs = {}, {}
    for name, file, mass in (("chassis", "Chassis.fmu", 400.0), ("wheel", "Wheel.fmu", 40.0)):
        path = thirdparty(f"osp-quarter-truck/{file}")
        index[name] = execution.add_local_slave(CosimLocalSlave(fmu_path=path, instance_name=name))
        refs[name] = {v.name: v.valueReference for v in read_model_description(path).modelVariables}
        execution.real_initial_value(index[name], refs[name]["mass"], mass)
        execution.string_initial_value(index[name], refs[name]["solverType"], "Euler")
        execution.real_initial_value(index[name], refs[name]["timeStep"], 1e-5)
    c, w, rc, rw = index["chassis"], index["wheel"], refs["chassis"], refs["wheel"]
    assert execution.connect_real_variables(c, rc["velocity"], w, rw["in_vel"]) == 0
    assert execution.connect_real_variables(w, rw["out_spring_damper_f"], c, rc["force"]) == 0
    assert algorithm.add_power_bond(c, rc["force"], rc["velocity"], w, rw["in_vel"], rw["out_spring_damper_f"]) == 0
    series = CosimObserver.create_time_series(buffer_size=100_000)
    execution.add_observer(series)
    last = CosimObserver.create_last_value()
    execution.add_observer(last)
    watched = [(c, rc["position"]), (w, rw["position"]), (c, rc["force"]), (c, rc["velocity"]),
               (w, rw["in_vel"]), (w, rw["out_spring_damper_f"])]
    for s, r in watched:
        series.start_time_series(s, r, CosimVariableType.REAL)
    times = [0.0]
    while times[-1] < stop - 1e-12:
        execution.step()
        times.append(execution.status().current_time * 1e-9)
    # Each sample by its step's number (libcosimpy 0.0.6 does not give the last step's).
    positions = np.full((len(times), 2), np.nan)
    for i, (s, r) in enumerate(watched[:2]):
        _, steps, values = series.time_series_real_samples(s, r, 0, len(times))
        positions[np.array(steps), i] = values
        positions[-1, i] = last.last_real_values(s, [r])[0]
    return np.array(times), positions


@pytest.mark.parametrize("tol,min_step,libcosim_steps", [(1e-6, 1e-5, 32_700), (1e-4, 1e-4, 3_490)])
def test_ecco_takes_libcosims_steps_on_the_quarter_truck(cosim, tmp_path, tol, min_step, libcosim_steps):
    """From libcosim's own configuration (its tolerances, or 1e-4 with a 1e-4 minimum step): the same
    steps as libcosim's ECCO (issue: within 2 %), at the same times, and the same chassis and wheel
    positions (issue: at 0.5 s within 1e-6 relative). libcosim runs past the stop time to the end of
    its last step; cosim cuts that step to end at 0.5 s, where libcosim's positions are interpolated."""
    folder = pathlib.Path(thirdparty("osp-quarter-truck/OspSystemStructure.xml")).parent
    ours = sphere_cosim.simulate(str(folder), stop_time=0.5, output=["chassis.position", "wheel.position"],
                                 ecco={"tolerance": tol, "min_step": min_step})
    times, positions = libcosim_ecco(tol, min_step)
    steps = len(times) - 1
    assert steps == libcosim_steps, "libcosimpy 0.0.6 as measured"
    assert abs((len(ours) - 1) - steps) <= 0.02 * steps
    common = len(ours) - 2
    assert np.abs(ours["time"][:common + 1] - times[:common + 1]).max() < 1e-12
    mine = np.column_stack([ours["chassis.position"], ours["wheel.position"]])
    assert np.nanmax(np.abs(mine[:common + 1] - positions[:common + 1])) <= 1e-9 * np.nanmax(np.abs(positions))
    known = ~np.isnan(positions[:, 0])
    at_stop = [np.interp(0.5, times[known], positions[known, i]) for i in range(2)]
    worst = max(abs(mine[-1, i] - at_stop[i]) / abs(at_stop[i]) for i in range(2))
    print(json.dumps({"tolerance": tol, "steps": [len(ours) - 1, steps], "relative difference at 0.5 s": worst}))
    assert worst <= 1e-6


def test_the_package_refuses_unknown_algorithms_and_ecco_settings_by_name(two_mass):
    with pytest.raises(sphere_cosim.CosimError, match="`magic` is not an algorithm: use fixed-step or ecco"):
        sphere_cosim.simulate(two_mass, stop_time=1.0, algorithm="magic")
    with pytest.raises(sphere_cosim.CosimError, match="`tol` is not an ECCO setting"):
        sphere_cosim.simulate(two_mass, stop_time=1.0, algorithm="ecco", ecco={"tol": 1e-3})
    with pytest.raises(sphere_cosim.CosimError, match="the ECCO step 0.01 must lie within MinimumStepSize 0.1"):
        sphere_cosim.simulate(two_mass, stop_time=1.0, step_size=0.01, algorithm="ecco", ecco={"min_step": 0.1})
    ecco = sphere_cosim.simulate(two_mass, stop_time=1.0, step_size=0.01, algorithm="ecco",
                                 ecco={"tolerance": 1e-3}, output=["m1.x"])
    assert ecco["time"][-1] == 1.0 and len(ecco) != 101


def test_threads_and_worker_processes_give_the_serial_ecco_csv(cosim, two_mass, tmp_path):
    """ECCO's steps come from values read on each instance's own thread or worker: the CSV of
    three threads, and of the spring in a worker process, is the serial one byte for byte."""
    flags = ("--stop", "2", "--step", "0.05", "--algorithm", "ecco", "--ecco-tolerance", "1e-4")
    csvs = []
    for extra in (("--threads", "1"), ("--threads", "3"), ("--isolate", "s")):
        out = tmp_path / f"d{len(csvs)}.csv"
        p = run(cosim, two_mass, out, *flags, *extra)
        assert p.returncode == 0, p.output
        csvs.append(out.read_bytes())
    assert csvs[0] == csvs[1] == csvs[2]
    assert csvs[0].count(b"\n") > 20
