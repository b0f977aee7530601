"""One campaign run: an FMU instance under fmpy's FMU2Slave, from instantiation to metrics.

This is what a Dask task executes (and what the serial path calls in-process). A run is a
pure function of its :class:`RunTask`: no global state other than a per-process cache of the
extracted FMU, so results do not depend on which worker runs which task, or in what order.

Metrics:
- mission FMUs (outputs `cross_track_rmse` / `mission_complete` / `cross_track_error`): the
  FMU's own cumulative outputs where it has them (`cross_track_rmse`, `max_depth_error`,
  `energy`), read at the end; otherwise computed from the outputs sampled every `step`;
  `time_to_complete` is the first communication point at which `mission_complete` is true
  (resolution: `step`), or the FMU's `time_to_complete` output if it has one;
- plant FMUs (AUVPlant, open loop): the run holds the trim commands (`trim.*` outputs) and
  measures against the straight track it started on (heading psi0 through the start point, at
  the start depth): cross-track = lateral offset, depth error = z - z(0), energy = integral of
  |T(n) u_r| dt with T(n) = a1 n|n| + a2 n + a3 (n in rev/s) from the run's parameters.
"""

from __future__ import annotations

import math
import shutil
import tempfile
import threading
from ctypes import byref
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    calloc,
    free,
)
from fmpy.logging import addLoggerProxy

# Value reference that no FMU of this project uses: inject_failure_at sets it, so the FMU itself
# answers fmi2Error (a real FMU error path, not a Python exception made up by the tool).
INJECTED_VR = 999_999

METRICS = ["cross_track_rmse", "max_depth_error", "time_to_complete", "energy"]


@dataclass
class RunTask:
    run_id: int
    sample_id: int
    controller: str
    fmu: str  # path
    mode: str  # "mission" or "plant"
    stop_time: float
    step: float
    values: dict  # FMU variable -> value, set in initialisation mode (scenario, controller, sample)
    inject_failure: bool = False
    record: dict = field(default_factory=dict)  # columns of the row: the sampled values


class _Fmu:
    """The extracted FMU and its modelDescription, cached per process."""

    def __init__(self, path: str):
        self.path = path
        self.md = read_model_description(path)
        self.unzip = extract(path, unzipdir=tempfile.mkdtemp(prefix="auvfmu-"))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = {n for n, v in self.vars.items() if v.causality == "output"}


_CACHE: dict = {}
_LOCK = threading.Lock()


def _fmu(path: str) -> _Fmu:
    p = Path(path)
    st = p.stat()
    key = (str(p), st.st_mtime_ns, st.st_size)
    with _LOCK:
        f = _CACHE.get(key)
        if f is None:
            f = _CACHE[key] = _Fmu(str(p))
    return f


def clear_cache() -> None:
    with _LOCK:
        for f in _CACHE.values():
            shutil.rmtree(f.unzip, ignore_errors=True)
        _CACHE.clear()


class _Instance:
    """An FMU2Slave with a logger that keeps the FMU's messages (for the row's message)."""

    def __init__(self, f: _Fmu, name: str):
        self.f = f
        self.messages: list[str] = []

        def log(env, instance, status, category, message):
            self.messages.append(message.decode(errors="replace"))

        self._logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        self.fmu = FMU2Slave(guid=f.md.guid, unzipDirectory=f.unzip,
                             modelIdentifier=f.md.coSimulation.modelIdentifier, instanceName=name)
        self.instantiated = False
        self.fmu.instantiate(callbacks=self.callbacks, loggingOn=False)
        self.instantiated = True

    def vr(self, name: str) -> int:
        return self.f.vars[name].valueReference

    def set(self, name: str, value) -> None:
        var = self.f.vars[name]
        vr = [var.valueReference]
        if var.type == "Real":
            self.fmu.setReal(vr, [float(value)])
        elif var.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        elif var.type in ("Integer", "Enumeration"):
            self.fmu.setInteger(vr, [int(value)])
        else:
            self.fmu.setString(vr, [str(value)])

    def get_reals(self, names) -> list[float]:
        return self.fmu.getReal([self.vr(n) for n in names])

    def close(self) -> None:
        if self.instantiated:
            try:
                self.fmu.terminate()
            except Exception:
                pass
            self.fmu.freeInstance()
            self.instantiated = False


def _thrust(params: dict, n_rpm: float) -> float:
    n = n_rpm / 60.0
    return params.get("a1", 0.0) * n * abs(n) + params.get("a2", 0.0) * n + params.get("a3", 0.0)


def _param(f: _Fmu, values: dict, name: str, fallback: float = 0.0) -> float:
    if name in values:
        return float(values[name])
    v = f.vars.get(name)
    return float(v.start) if v is not None and v.start is not None else fallback


def run(task: RunTask) -> dict:
    """Runs one task; never raises: an error is a row with status "error" and its message."""
    row = {"run_id": task.run_id, "sample_id": task.sample_id, "controller": task.controller,
           **task.record}
    row.update({m: math.nan for m in METRICS})
    row.update({"completed": False, "status": "error", "message": ""})
    inst = None
    try:
        f = _fmu(task.fmu)
        inst = _Instance(f, f"run{task.run_id}")
        fmu = inst.fmu
        fmu.setupExperiment(startTime=0.0, stopTime=task.stop_time)
        fmu.enterInitializationMode()
        for name, value in task.values.items():
            inst.set(name, value)
        if task.inject_failure:
            fmu.setReal([INJECTED_VR], [0.0])  # the FMU answers fmi2Error
        fmu.exitInitializationMode()
        metrics = _mission(inst, task) if task.mode == "mission" else _plant(inst, task)
        row.update(metrics)
        row["status"] = "ok" if (task.mode == "plant" or row["completed"]) else "incomplete"
        if row["status"] == "incomplete":
            row["message"] = f"mission not complete at stop_time = {task.stop_time} s"
    except Exception as e:  # an FMU error, a blow-up, a broken FMU: recorded, never raised
        errors = [m for m in (inst.messages if inst else []) if m]
        detail = errors[-1] if errors else ""
        text = f"{type(e).__name__}: {e}"
        if task.inject_failure:
            text = f"injected failure (inject_failure_at): {text}"
        row["message"] = f"{text}; FMU: {detail}" if detail else text
        row["status"] = "error"
    finally:
        if inst is not None:
            try:
                inst.close()
            except Exception:
                pass
    return row


def _steps(task: RunTask) -> int:
    return max(1, int(round(task.stop_time / task.step)))


def _mission(inst: _Instance, task: RunTask) -> dict:
    f = inst.f
    outs = f.outputs
    fmu = inst.fmu
    h = task.step
    n = _steps(task)
    complete_var = f.vars.get("mission_complete") if "mission_complete" in outs else None
    sampled = [name for name in ("cross_track_error", "depth_error", "n_prop", "u_r")
               if name in outs and not (name == "cross_track_error" and "cross_track_rmse" in outs)]
    sampled_vr = [inst.vr(s) for s in sampled]
    thrust_params = _params(inst, task)
    sum_sq = 0.0
    depth_max = 0.0
    energy = 0.0
    count = 0
    t_complete = math.nan
    completed = False
    for k in range(n):
        t = k * h
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        if sampled_vr:
            vals = dict(zip(sampled, fmu.getReal(sampled_vr)))
            e = vals.get("cross_track_error")
            if e is not None:
                sum_sq += e * e
                count += 1
            if "depth_error" in vals:
                depth_max = max(depth_max, abs(vals["depth_error"]))
            if "n_prop" in vals and "u_r" in vals:
                energy += abs(_thrust(thrust_params, vals["n_prop"]) * vals["u_r"]) * h
        if complete_var is not None:
            if complete_var.type == "Boolean":
                done = fmu.getBoolean([complete_var.valueReference])[0]
            else:
                done = fmu.getReal([complete_var.valueReference])[0] > 0.5
            if done:
                completed = True
                t_complete = (k + 1) * h
                break
    res = {"completed": completed, "time_to_complete": t_complete}
    if "time_to_complete" in outs and completed:
        res["time_to_complete"] = inst.get_reals(["time_to_complete"])[0]
    res["cross_track_rmse"] = (inst.get_reals(["cross_track_rmse"])[0] if "cross_track_rmse" in outs
                               else (math.sqrt(sum_sq / count) if count else math.nan))
    res["max_depth_error"] = (inst.get_reals(["max_depth_error"])[0] if "max_depth_error" in outs
                              else (depth_max if "depth_error" in outs else math.nan))
    res["energy"] = (inst.get_reals(["energy"])[0] if "energy" in outs
                     else (energy if {"n_prop", "u_r"} <= outs else math.nan))
    return res


def _params(inst: _Instance, task: RunTask) -> dict:
    return {k: _param(inst.f, task.values, k) for k in ("a1", "a2", "a3")}


def _plant(inst: _Instance, task: RunTask) -> dict:
    f = inst.f
    fmu = inst.fmu
    h = task.step
    n = _steps(task)
    trim = inst.get_reals(["trim.n_prop", "trim.delta_s", "trim.delta_r"])
    inputs = ["n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2"]
    fmu.setReal([inst.vr(i) for i in inputs], [trim[0], trim[1], trim[1], trim[2], trim[2]])
    names = ["x", "y", "z", "u_r"]
    vrs = [inst.vr(s) for s in names]
    x0, y0, z0, _ = fmu.getReal(vrs)
    psi0 = _param(f, task.values, "psi0")
    cpsi, spsi = math.cos(psi0), math.sin(psi0)
    thrust = _thrust(_params(inst, task), trim[0])
    sum_sq = 0.0
    depth_max = 0.0
    energy = 0.0
    for k in range(n):
        fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        x, y, z, u_r = fmu.getReal(vrs)
        e = -(x - x0) * spsi + (y - y0) * cpsi  # positive to starboard of the start track
        sum_sq += e * e
        depth_max = max(depth_max, abs(z - z0))
        energy += abs(thrust * u_r) * h
    return {"completed": True, "time_to_complete": n * h, "cross_track_rmse": math.sqrt(sum_sq / n),
            "max_depth_error": depth_max, "energy": energy}
