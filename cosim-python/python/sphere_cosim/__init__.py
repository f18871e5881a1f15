"""Co-simulation of FMI 2.0 and 3.0 FMUs and SSP systems with the cosim engine, from Python.

    import sphere_cosim
    result = sphere_cosim.simulate("SphereRobot.ssp", stop_time=60, step_size=0.01)
    result["plant.x"]                       # a numpy structured array, as fmpy.simulate_fmu gives

``simulate`` runs a system (.ssp, .ssd) or one FMU (.fmu) as ``cosim run`` does and returns the
recorded values; ``Simulation`` steps one from Python (a controller or an agent in the loop);
``inspect`` describes one; ``sweep`` runs cases of start values, on threads or on a Dask cluster.
Every failure is a ``CosimError`` carrying cosim's message.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from ._native import CosimError
from ._sweep import distribute, sweep

__all__ = ["simulate", "Simulation", "inspect", "sweep", "distribute", "CosimError", "Variable", "Model",
           "Component", "Connection", "StartValue", "Stage", "System"]

PathLike = Union[str, "os.PathLike[str]"]


def _worker_command() -> List[str]:
    """Isolated FMUs run in worker processes of this interpreter (the wheel has no program)."""
    return [sys.executable, "-m", "sphere_cosim._worker"]


def _settings(settings: Dict[str, Any]) -> Dict[str, Any]:
    given = {k: v for k, v in settings.items() if v is not None}
    if given.get("isolate") and "worker" not in given:
        given["worker"] = _worker_command()
    return given


def _as_array(recorded: tuple) -> np.ndarray:
    """The native recording as a numpy structured array: the numeric fields are the packed rows
    themselves (no copy); with text columns (String as object, Int64/UInt64 as int64 or uint64)
    the fields are put in the CSV's column order."""
    fields, rows, texts = recorded
    numeric = np.frombuffer(rows, dtype=np.dtype(fields))
    if not texts:
        return numeric
    names = [name for name, _ in fields]
    text_arrays = {}
    for position, name, kind, values in texts:
        if kind == "int":
            fits = all(-2**63 <= v < 2**63 for v in values)
            text_arrays[name] = np.array(values, dtype=np.int64 if fits else np.uint64)
        else:
            text_arrays[name] = np.array(values, dtype=object)
        names.insert(position + 1, name)
    dtype = [(n, text_arrays[n].dtype if n in text_arrays else numeric.dtype[n]) for n in names]
    result = np.empty(len(numeric), dtype=dtype)
    for n in names:
        result[n] = text_arrays[n] if n in text_arrays else numeric[n]
    return result


class Simulation:
    """A system or one FMU, loaded and instantiated, stepped from Python.

        sim = Simulation("SphereRobot.ssp", stop_time=10, step_size=0.01)
        sim.initialize()
        while sim.step():                     # one communication step
            if sim.get("controller.position_error") < 0.01:
                sim.set("plant.noise_sigma", 0.0)   # an input no connection feeds
        result = sim.result()
        sim.terminate()

    The exchange between FMUs and every check are ``cosim run``'s. Names are ``INSTANCE.VARIABLE``
    (for one FMU: the bare name). The settings are ``simulate``'s. It is also a context manager
    (``terminate`` on exit).
    """

    def __init__(self, path: PathLike, **settings: Any) -> None:
        self._native = _native.Simulation(os.fspath(path), **_settings(settings))

    def initialize(self) -> None:
        """Set up every FMU, apply the start values and initialize; ``time`` is the start time."""
        self._native.initialize()

    def step(self) -> bool:
        """Exchange and record the current point, step every FMU to the next; at the stop time
        its point is recorded too. Returns whether steps remain."""
        return self._native.step()

    def step_until(self, time: float) -> bool:
        """Step until the next communication point is at or after ``time`` (or the stop time)."""
        return self._native.step_until(float(time))

    def run(self) -> np.ndarray:
        """Step to the stop time (initializing first if needed); returns ``result()``."""
        self._native.run()
        return self.result()

    def get(self, name: str) -> Any:
        """The value the FMU holds now (float, int, bool or str)."""
        return self._native.get(name)

    def set(self, name: str, value: Any) -> None:
        """Set an input no connection feeds, or a tunable parameter, before the next step."""
        self._native.set(name, value)

    def result(self) -> np.ndarray:
        """Every point recorded so far, as ``simulate`` returns them."""
        return _as_array(self._native.columns_data())

    def terminate(self) -> None:
        """End the run at the current point (every FMU terminated; freed with the object)."""
        self._native.terminate()

    @property
    def time(self) -> float:
        """The time of the next communication point."""
        return self._native.time

    @property
    def stop_time(self) -> float:
        return self._native.stop_time

    @property
    def step_size(self) -> float:
        return self._native.step_size

    @property
    def columns(self) -> List[str]:
        """The recorded variables, named as in the CSV."""
        return self._native.columns

    @property
    def instances(self) -> List[str]:
        return self._native.instances

    @property
    def order(self) -> List[str]:
        """The step order, an algebraic loop as ``{a, b}``."""
        return self._native.order

    @property
    def finished(self) -> bool:
        return self._native.finished

    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.terminate()


def simulate(path: PathLike, stop_time: Optional[float] = None, step_size: Optional[float] = None,
             start_values: Optional[Dict[str, Any]] = None, output: Optional[Sequence[str]] = None,
             interface: Union[str, Dict[str, str], None] = None,
             relative_tolerance: Optional[float] = None, absolute_tolerance: Optional[float] = None,
             solver: Union[str, Dict[str, str], None] = None, jacobi: bool = False,
             strict: bool = False, loop_tolerance: Optional[float] = None,
             loop_max_iterations: Optional[int] = None, event_mode: bool = False,
             threads: Optional[int] = None, isolate: Union[bool, Sequence[str], None] = None,
             timeout: Optional[float] = None, fmu_logging: bool = True, algorithm: Optional[str] = None,
             ecco: Optional[Dict[str, float]] = None, rollback: bool = False) -> np.ndarray:
    """Simulate a system (.ssp archive, .ssd file, OSP configuration) or one FMU as ``cosim run`` does.

    Returns a numpy structured array: ``time``, then one field per recorded variable named as in
    the CSV (``INSTANCE.VARIABLE``; one FMU's bare), float64, int64, bool or str (object) by type.

    stop_time, step_size: default the model's DefaultExperiment (one FMU: start + 1 s and FMPy's
        step rule; a system: stopTime and 0.01 s).
    start_values: ``{"plant.x0": 2.5}`` (one FMU: ``{"x0": 2.5}``), set before initialization.
    output: the variables to record [default: every output].
    interface: ``"cs"``, ``"me"``, ``"se"`` or ``"any"`` (one FMU), or per instance as a dict.
    relative_tolerance, absolute_tolerance: given to the FMUs and Model Exchange solvers.
    solver: ``"dopri5"``, ``"bdf"`` or ``"auto"`` for Model Exchange FMUs, or per instance.
    jacobi: step every FMU from the previous values instead of in feedthrough order.
    strict: warnings (start values not held, model description faults) become errors.
    loop_tolerance, loop_max_iterations: algebraic loops' fixed-point iteration.
    event_mode: FMI 3.0 Co-Simulation FMUs run in Event Mode with early return.
    threads: threads the FMUs step on (the result is the same for every number).
    isolate: True, or instance names: those FMUs run in worker processes, so that a crash or a
        hang ends the run with a CosimError naming it (``timeout``: seconds a call may take).
    fmu_logging: the FMUs' warnings and errors go to stderr.
    algorithm: ``"fixed-step"`` or ``"ecco"`` (the power bonds' energy residual sets each step)
        [default: the system's, an OSP configuration's ``<Algorithm>``].
    ecco: ECCO's settings over the system's, by ``cosim run``'s ``--ecco-NAME`` names:
        ``{"tolerance": 1e-4, "min_step": 1e-5}`` (also rtol, atol, max_step, safety, min_rate,
        max_rate, p_gain, i_gain).
    rollback: ECCO takes a step above its tolerance again, smaller, from the FMUs' saved states.

    Ctrl-C stops the run between steps (KeyboardInterrupt); the GIL is released while it runs.
    """
    settings = dict(stop_time=stop_time, step_size=step_size, start_values=start_values,
                    output=None if output is None else list(output), interface=interface,
                    relative_tolerance=relative_tolerance, absolute_tolerance=absolute_tolerance,
                    solver=solver, jacobi=jacobi, strict=strict, loop_tolerance=loop_tolerance,
                    loop_max_iterations=loop_max_iterations, event_mode=event_mode,
                    threads=threads, isolate=isolate, timeout=timeout, fmu_logging=fmu_logging,
                    algorithm=algorithm, ecco=ecco, rollback=rollback)
    sim = Simulation(path, **settings)
    try:
        sim.run()
    finally:
        sim.terminate()
    return sim.result()


@dataclass
class Variable:
    name: str
    value_reference: int
    type: str
    causality: str
    variability: str
    initial: Optional[str]
    start: Optional[str]
    unit: Optional[str]
    description: Optional[str]


@dataclass
class Model:
    """An FMU's model description."""
    fmi_version: str
    model_name: str
    model_identifier: str
    guid: str
    generation_tool: str
    description: str
    interfaces: List[str]
    #: (start, stop, step, tolerance), None where not given.
    default_experiment: Tuple[Optional[float], Optional[float], Optional[float], Optional[float]]
    variables: List[Variable] = field(default_factory=list)

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(name)


@dataclass
class Component:
    name: str
    fmu: str
    implementation: str
    model: Model


@dataclass
class Connection:
    start: str
    end: str
    #: The SSP transformation, described (None: none).
    transformation: Optional[str]
    #: Unit conversion (factor, offset), None where the units agree.
    unit_conversion: Optional[Tuple[float, float]]


@dataclass
class StartValue:
    name: str
    value: str
    #: Where it comes from (a parameter binding, the model's start, ...).
    origin: str


@dataclass
class Stage:
    """A step of the Gauss-Seidel order: one FMU, or an algebraic loop solved by iteration."""
    instances: List[str]
    is_loop: bool
    through: List[str]


@dataclass
class System:
    name: str
    components: List[Component]
    connections: List[Connection]
    start_values: List[StartValue]
    order: List[Stage]


def _model(d: dict) -> Model:
    variables = [Variable(**v) for v in d.pop("variables")]
    return Model(**d, variables=variables)


def inspect(path: PathLike) -> Union[Model, System]:
    """An FMU's model description (``Model``), or a system's components, connections, start values
    and step order (``System``), as ``cosim inspect`` shows them."""
    d = _native.inspect(os.fspath(path))
    if d["kind"] == "fmu":
        return _model(d["model"])
    return System(
        name=d["name"],
        components=[Component(c["name"], str(c["fmu"]), c["implementation"], _model(c["model"]))
                    for c in d["components"]],
        connections=[Connection(*c) for c in d["connections"]],
        start_values=[StartValue(*s) for s in d["start_values"]],
        order=[Stage(list(names), is_loop, list(through)) for names, is_loop, through in d["order"]],
    )
