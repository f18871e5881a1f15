"""Closed forms of the sphere's kinematics (SPEC section 2), for checking the FMUs from outside."""
import math


def constant_inputs_closed_form(t, u1, u2, R=0.3, x0=0.0, y0=0.0, psi0=0.0, beta0=0.0, phi0=0.0):
    """beta, psi, phi for constant inputs; x, y too when u2 = 0 (a circular arc)."""
    beta = beta0 + u2 * t
    if u2 == 0.0:
        psi = psi0 + u1 * t * math.sin(beta0)
    else:
        psi = psi0 - (u1 / u2) * (math.cos(beta0 + u2 * t) - math.cos(beta0))
    phi = phi0 + u1 * t
    x = y = None
    if u2 == 0.0:
        omega = u1 * math.sin(beta0)
        speed = R * u1 * math.cos(beta0)
        if omega == 0.0:
            x = x0 + speed * t * math.sin(psi0)
            y = y0 - speed * t * math.cos(psi0)
        else:
            x = x0 - speed / omega * (math.cos(psi0 + omega * t) - math.cos(psi0))
            y = y0 - speed / omega * (math.sin(psi0 + omega * t) - math.sin(psi0))
    return dict(x=x, y=y, psi=psi, beta=beta, phi=phi)


def capturing_callbacks(messages):
    """FMI 2.0 callbacks whose logger appends (status, category, message) to `messages`.

    FMPy's logger proxy formats the variadic C call before it reaches Python."""
    from fmpy import calloc, free
    from fmpy.fmi2 import (fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                           fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)
    from fmpy.logging import addLoggerProxy
    from ctypes import byref

    def log(_env, _name, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(log)
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    addLoggerProxy(byref(callbacks))
    return callbacks


class Fmi3Slave:
    """FMPy's FMU3Slave under the FMI 2.0 names the loops here use, so that one loop drives both
    versions with the same calls in the same order."""

    def __init__(self, fmu):
        self.fmu = fmu

    def getReal(self, vrs):
        return self.fmu.getFloat64(vrs)

    def setReal(self, vrs, values):
        self.fmu.setFloat64(vrs, values)

    def setInteger(self, vrs, values):
        self.fmu.setInt32(vrs, values)

    def setupExperiment(self, startTime):
        self.start = startTime

    def enterInitializationMode(self):
        self.fmu.enterInitializationMode(startTime=self.start)

    def exitInitializationMode(self):
        self.fmu.exitInitializationMode()

    def doStep(self, currentCommunicationPoint, communicationStepSize):
        self.fmu.doStep(currentCommunicationPoint=currentCommunicationPoint,
                        communicationStepSize=communicationStepSize)

    def terminate(self):
        self.fmu.terminate()

    def freeInstance(self):
        self.fmu.freeInstance()


def open_slave(fmu_path, directory, model_identifier, name, messages=None):
    """Unzip and instantiate an FMU as FMPy's FMU2Slave, or FMU3Slave (wrapped in Fmi3Slave) for an
    FMI 3.0 FMU; returns (fmu, value references by name)."""
    import zipfile
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(fmu_path)
    unzipdir = directory / name
    with zipfile.ZipFile(fmu_path) as z:
        z.extractall(unzipdir)
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    if md.fmiVersion.startswith("3."):
        fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=model_identifier,
                        instanceName=name)
        fmu.instantiate(loggingOn=False)
        return Fmi3Slave(fmu), vrs
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=model_identifier,
                    instanceName=name)
    callbacks = capturing_callbacks(messages) if messages is not None else None
    fmu.instantiate(callbacks=callbacks, loggingOn=messages is not None)
    fmu._keep_callbacks = callbacks  # the C side holds a pointer to them
    return fmu, vrs


# The paper's scenarios as start values (SPEC section 6).
SCENARIOS = {
    "line": dict(controller=dict(trajectory=1, line_heading=math.pi / 4, line_speed=0.3,
                                 fx=1.0, fy=1.0, fpsi=4.0, fbeta=3.0),
                 plant=dict(x0=-0.5 * math.sin(math.pi / 4), y0=0.5 * math.cos(math.pi / 4),
                            psi0=3 * math.pi / 4 - 0.3),
                 stop=120.0),
    "circle": dict(controller=dict(trajectory=2, circle_radius=2.0, circle_rate=0.15),
                   plant=dict(x0=2.5, y0=0.0, psi0=math.pi + 0.3), stop=300.0),
}
MEASURED = ["x", "y", "psi", "beta"]
MOTORS = ["motor1_speed", "motor2_speed"]


def set_start(fmu, fmu_path, values):
    """Start values by name, as Real or Integer per the model description."""
    from fmpy import read_model_description
    md = read_model_description(fmu_path)
    kinds = {v.name: (v.type, v.valueReference) for v in md.modelVariables}
    for name, value in values.items():
        kind, vr = kinds[name]
        if kind in ("Integer", "Int32"):
            fmu.setInteger([vr], [int(value)])
        else:
            fmu.setReal([vr], [float(value)])


def coupled_loop(plant_fmu, controller_fmu, tmp_path, name, noise_sigma=0.0, h=0.01):
    """Plant and controller in FMU2Slave instances, in the paper's zero-delay order (SPEC section 7):
    read the plant, set and read the controller, set the plant, step both. Rows: (t, position_error,
    motor1_speed, motor2_speed)."""
    spec = SCENARIOS[name]
    plant, pvr = open_slave(plant_fmu, tmp_path, "SpherePlant", f"plant-{name}-{noise_sigma}")
    ctrl, cvr = open_slave(controller_fmu, tmp_path, "SphereController", f"ctrl-{name}-{noise_sigma}")
    set_start(plant, plant_fmu, spec["plant"])
    set_start(ctrl, controller_fmu, dict(spec["controller"], noise_sigma=noise_sigma, noise_seed=1))
    for fmu in (plant, ctrl):
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
    n = round(spec["stop"] / h)
    rows = []
    for k in range(n + 1):
        t = k * h
        q = plant.getReal([pvr[v] for v in MEASURED])
        ctrl.setReal([cvr[v] for v in MEASURED], q)
        u = ctrl.getReal([cvr[v] for v in MOTORS])
        rows.append((t, ctrl.getReal([cvr["position_error"]])[0], *u))
        if k == n:
            break
        plant.setReal([pvr[v] for v in MOTORS], u)
        ctrl.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        plant.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    for fmu in (plant, ctrl):
        fmu.terminate()
        fmu.freeInstance()
    return rows


def swapped_ssp(ssp, replacements, out, ssd=None):
    """`ssp` with some of its resources/*.fmu replaced (a system of FMI 2.0 and 3.0 FMUs) and, given
    `ssd` (text -> text), its SystemStructure.ssd rewritten."""
    import zipfile
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            name = item.filename
            if name in replacements:
                dst.write(replacements[name], name)
            elif name == "SystemStructure.ssd" and ssd is not None:
                dst.writestr(item, ssd(src.read(name).decode()))
            else:
                dst.writestr(item, src.read(name))
    return out


def as_ssp2(text):
    """An SSP 1.0 SystemStructure.ssd as SSP 2.0 writes it for FMI 3.0 FMUs: version 2.0, the FMI 3.0
    connector and parameter types (Float64, Int32)."""
    for old, new in (('version="1.0"', 'version="2.0"'), ("<ssc:Real", "<ssc:Float64"),
                     ("<ssc:Integer", "<ssc:Int32"), ("<ssv:Real", "<ssv:Float64"), ("<ssv:Integer", "<ssv:Int32")):
        assert old in text, old
        text = text.replace(old, new)
    return text
