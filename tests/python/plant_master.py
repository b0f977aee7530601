"""A small FMI master for AUVPlant built on fmpy's low-level classes.

It records every message the FMU logs (through fmpy's varargs logger proxy), finds value
references by name from the modelDescription, and steps Co-Simulation with communication
points computed by multiplication (k * dt), as a careful master does.
"""

from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy.fmi2 import calloc, free  # the C allocator fmpy itself hands to FMUs
from fmpy.logging import addLoggerProxy
from ctypes import byref



@dataclass
class Message:
    status: int
    category: str
    text: str


@dataclass
class Plant:
    """One instance of an FMU (AUVPlant by default) with a message log."""

    fmu_path: Path
    fmi_type: str = "CoSimulation"
    instance_name: str = "plant"
    messages: list = field(default_factory=list)

    def __post_init__(self):
        self.md = read_model_description(str(self.fmu_path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.unzip = extract(str(self.fmu_path))
        cls = FMU2Slave if self.fmi_type == "CoSimulation" else FMU2Model
        ident = (self.md.coSimulation if self.fmi_type == "CoSimulation" else self.md.modelExchange).modelIdentifier
        self.fmu = cls(
            guid=self.md.guid, unzipDirectory=self.unzip, modelIdentifier=ident, instanceName=self.instance_name
        )

        def log(env, name, status, category, message):
            self.messages.append(Message(status, category.decode(), message.decode()))

        self._logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        self.time = 0.0

    # --- by name -------------------------------------------------------------------------
    def vr(self, name: str) -> int:
        return self.vars[name].valueReference

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.vr(n) for n in names])

    def set(self, **values: float) -> None:
        names = list(values)
        self.fmu.setReal([self.vr(n) for n in names], [values[n] for n in names])

    def set_parameters(self, values: dict) -> None:
        for name, value in values.items():
            t = self.vars[name].type
            if t == "Real":
                self.fmu.setReal([self.vr(name)], [float(value)])
            elif t == "Boolean":
                self.fmu.setBoolean([self.vr(name)], [bool(value)])
            else:
                self.fmu.setInteger([self.vr(name)], [int(value)])

    # --- life cycle ------------------------------------------------------------------------
    def initialize(self, parameters: dict | None = None, start_time: float = 0.0) -> None:
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.set_parameters(parameters or {})
        self.fmu.exitInitializationMode()
        self.time = start_time

    def feed_trim(self, rudder_step: float = 0.0, stern_step: float = 0.0) -> dict:
        n, ds, dr = self.get("trim.n_prop", "trim.delta_s", "trim.delta_r")
        u = dict(n_prop=n, delta_s1=ds + stern_step, delta_s2=ds + stern_step,
                 delta_r1=dr + rudder_step, delta_r2=dr + rudder_step)
        self.set(**u)
        return u

    def step(self, h: float) -> None:
        self.fmu.doStep(currentCommunicationPoint=self.time, communicationStepSize=h)
        self.time += h

    def close(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()
        shutil.rmtree(self.unzip, ignore_errors=True)

    def texts(self) -> list[str]:
        return [m.text for m in self.messages]


def run_rudder_step(plant: Plant, comm_steps: list[float], outputs: list[str], step_at: float = 5.0,
                    rudder_deg: float = 5.0) -> list[tuple[float, list[float]]]:
    """From trim: trim inputs, +rudder_deg on both rudders from step_at; record outputs after
    each communication step. Communication points are exact sums of the given steps."""
    base = plant.feed_trim()
    rows = [(plant.time, plant.get(*outputs))]
    t = 0.0
    for h in comm_steps:
        if t >= step_at - 1e-12:
            plant.set(delta_r1=base["delta_r1"] + math.radians(rudder_deg),
                      delta_r2=base["delta_r2"] + math.radians(rudder_deg))
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t = t + h
        plant.time = t
        rows.append((t, plant.get(*outputs)))
    return rows
