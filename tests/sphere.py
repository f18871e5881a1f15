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


def open_slave(fmu_path, directory, model_identifier, name, messages=None):
    """Unzip and instantiate an FMU as FMPy's FMU2Slave; returns (fmu, value references by name)."""
    import zipfile
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(fmu_path)
    unzipdir = directory / name
    with zipfile.ZipFile(fmu_path) as z:
        z.extractall(unzipdir)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir), modelIdentifier=model_identifier,
                    instanceName=name)
    callbacks = capturing_callbacks(messages) if messages is not None else None
    fmu.instantiate(callbacks=callbacks, loggingOn=messages is not None)
    fmu._keep_callbacks = callbacks  # the C side holds a pointer to them
    return fmu, {v.name: v.valueReference for v in md.modelVariables}
