"""One campaign run: an FMU instance under fmpy's FMU2Slave, from instantiation to metrics.

This is what a Dask task executes (and what the serial path calls in-process). A run is a
pure function of its :class:`RunTask`; the only state is per process: the FMU's binary is
loaded ONCE per process (worker) and every run instantiates and frees its own instance of it
(fmi2Instantiate .. fmi2FreeInstance, never a library unload: each load/unload cycle of a shared
library costs memory, about 80 KB a run when fmpy's freeInstance() unloaded it after every run).
The FMU is extracted into a temporary folder that is removed as soon as the library is loaded
(the project's FMUs read no resources; an FMU with resources keeps its folder until the process
exits or clear_cache() runs).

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

import atexit
import ctypes
import math
import os
import shutil
import tempfile
import threading
import zipfile
from ctypes import byref
from dataclasses import dataclass, field
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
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

# Outputs a trajectory (RunTask.trajectory) records when the FMU has them.
TRAJECTORY = ["x", "y", "z", "psi", "theta", "u_r", "cross_track_error", "depth_error", "n_prop",
              "delta_s1", "delta_r1"]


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
    trajectory: bool = False  # also return the outputs at every communication point


class _Loop:
    """fmi2DoStep, fmi2GetReal and fmi2GetBoolean of the loaded library, called directly with
    the argument types declared once: a run's loop makes ~800 doSteps, and fmpy's wrappers
    (new ctypes arrays for every get, a logger check and a lookup per call) cost the Python
    side of a run as much again as those calls themselves. A status above fmi2Warning raises
    the exception fmpy raises, with its message, so an error row reads the same."""

    def __init__(self, dll):
        c_int, c_double, c_size_t, c_void_p = ctypes.c_int, ctypes.c_double, ctypes.c_size_t, ctypes.c_void_p
        vrs = ctypes.POINTER(ctypes.c_uint)
        # dll[name] makes a function object of its own: fmpy's (dll.name) keep their settings.
        self.do_step = dll["fmi2DoStep"]
        self.do_step.argtypes = [c_void_p, c_double, c_double, c_int]
        self.get_real = dll["fmi2GetReal"]
        self.get_real.argtypes = [c_void_p, vrs, c_size_t, ctypes.POINTER(c_double)]
        self.get_boolean = dll["fmi2GetBoolean"]
        self.get_boolean.argtypes = [c_void_p, vrs, c_size_t, ctypes.POINTER(c_int)]
        for f in (self.do_step, self.get_real, self.get_boolean):
            f.restype = c_int


def _failed(function: str, status: int) -> None:
    if status > 1:  # above fmi2Warning, as fmpy checks
        raise FMICallException(function=function, status=status)


class _Fmu:
    """The FMU loaded once in this process: modelDescription, the binary, one logger."""

    def __init__(self, path: str):
        self.path = path
        self.md = read_model_description(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.outputs = {n for n, v in self.vars.items() if v.causality == "output"}
        self.unzip = extract(path, unzipdir=tempfile.mkdtemp(prefix="auvfmu-"))
        self.messages: list[str] = []

        def log(env, instance, status, category, message):
            self.messages.append(message.decode(errors="replace"))

        self._logger = fmi2CallbackLoggerTYPE(log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(self.callbacks))
        global LOADS
        LOADS += 1
        # The constructor loads the shared library; it stays loaded for the process's life.
        self.slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                               modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="run")
        self.loop = _Loop(self.slave.dll)
        with zipfile.ZipFile(path) as z:
            has_resources = any(n.startswith("resources/") and not n.endswith("/") for n in z.namelist())
        if not has_resources:
            # dlopen keeps the mapped library; nothing else reads the folder.
            shutil.rmtree(self.unzip, ignore_errors=True)

    def close(self) -> None:
        shutil.rmtree(self.unzip, ignore_errors=True)


LOADS = 0  # library loads in this process (one per FMU, whatever the number of runs)
_CACHE: dict = {}
_LOCK = threading.Lock()
# Runs in one process share the one loaded library, so they go one at a time (a Dask worker
# has one thread; this guards a threaded worker all the same).
_RUN_LOCK = threading.Lock()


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
    """Unloads nothing (see above) but forgets the FMUs and removes their folders."""
    with _LOCK:
        for f in _CACHE.values():
            f.close()
        _CACHE.clear()


atexit.register(clear_cache)


def loaded() -> dict:
    """What this process has loaded (pid and FMU paths): for the tests and the probe."""
    return {"pid": os.getpid(), "fmus": sorted(k[0] for k in _CACHE), "loads": LOADS}


class _Instance:
    """One run's instance of the process's loaded FMU."""

    def __init__(self, f: _Fmu, name: str):
        self.f = f
        f.messages.clear()
        self.messages = f.messages
        self.fmu = f.slave
        self.fmu.instanceName = name
        self.instantiated = False
        self.fmu.instantiate(callbacks=f.callbacks, loggingOn=False)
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
            # fmi2FreeInstance only: fmpy's freeInstance() would also unload the library.
            self.fmu.fmi2FreeInstance(self.fmu.component)
            self.fmu.component = None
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
    with _RUN_LOCK:
        return _run(task, row)


def _run(task: RunTask, row: dict) -> dict:
    inst = None
    traj: list | None = [] if task.trajectory else None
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
        metrics = (_mission(inst, task, traj) if task.mode == "mission" else _plant(inst, task, traj))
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
    if traj is not None:
        row["trajectory"] = traj
    return row


def _steps(task: RunTask) -> int:
    return max(1, int(round(task.stop_time / task.step)))


def run_batch(tasks: list[RunTask]) -> list[dict]:
    """One Dask task: a few runs in order (run never raises). Lives here so that a worker needs
    this module and fmpy only."""
    return [run(t) for t in tasks]


def _recorder(inst: _Instance, traj: list | None):
    """f(t): appends {t, outputs of TRAJECTORY} to traj (None: records nothing)."""
    if traj is None:
        return None
    names = [n for n in TRAJECTORY if n in inst.f.outputs]
    vrs = [inst.vr(n) for n in names]

    def rec(t: float) -> None:
        traj.append({"t": t, **dict(zip(names, inst.fmu.getReal(vrs)))})

    rec(0.0)
    return rec


def _mission(inst: _Instance, task: RunTask, traj: list | None = None) -> dict:
    f = inst.f
    outs = f.outputs
    loop = f.loop
    comp = inst.fmu.component
    h = task.step
    n = _steps(task)
    complete_var = f.vars.get("mission_complete") if "mission_complete" in outs else None
    # Read every step only what the FMU does not total itself (AUVMission has the cumulative
    # cross_track_rmse, max_depth_error and energy: then only mission_complete is read).
    need_e = "cross_track_error" in outs and "cross_track_rmse" not in outs
    need_depth = "depth_error" in outs and "max_depth_error" not in outs
    need_energy = {"n_prop", "u_r"} <= outs and "energy" not in outs
    sampled = [name for name, needed in (("cross_track_error", need_e), ("depth_error", need_depth),
                                         ("n_prop", need_energy), ("u_r", need_energy)) if needed]
    n_sampled = len(sampled)
    sampled_vr = (ctypes.c_uint * max(1, n_sampled))(*[inst.vr(s) for s in sampled])
    vals = (ctypes.c_double * max(1, n_sampled))()
    i_e, i_depth = (sampled.index(x) if x in sampled else -1 for x in ("cross_track_error", "depth_error"))
    i_n, i_u = (sampled.index(x) if x in sampled else -1 for x in ("n_prop", "u_r"))
    if complete_var is not None:
        complete_vr = (ctypes.c_uint * 1)(complete_var.valueReference)
        boolean = complete_var.type == "Boolean"
        done_buf = (ctypes.c_int * 1)() if boolean else (ctypes.c_double * 1)()
        get_done, get_name = ((loop.get_boolean, "fmi2GetBoolean") if boolean else (loop.get_real, "fmi2GetReal"))
    thrust_params = _params(inst, task)
    rec = _recorder(inst, traj)
    do_step, get_real = loop.do_step, loop.get_real
    sum_sq = 0.0
    depth_max = 0.0
    energy = 0.0
    count = 0
    t_complete = math.nan
    completed = False
    for k in range(n):
        status = do_step(comp, k * h, h, 1)
        if status > 1:
            _failed("fmi2DoStep", status)
        if rec:
            rec((k + 1) * h)
        if n_sampled:
            _failed("fmi2GetReal", get_real(comp, sampled_vr, n_sampled, vals))
            if i_e >= 0:
                e = vals[i_e]
                sum_sq += e * e
                count += 1
            if i_depth >= 0:
                depth_max = max(depth_max, abs(vals[i_depth]))
            if i_n >= 0:
                energy += abs(_thrust(thrust_params, vals[i_n]) * vals[i_u]) * h
        if complete_var is not None:
            status = get_done(comp, complete_vr, 1, done_buf)
            if status > 1:
                _failed(get_name, status)
            if (done_buf[0] != 0) if boolean else (done_buf[0] > 0.5):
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


def _plant(inst: _Instance, task: RunTask, traj: list | None = None) -> dict:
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
    rec = _recorder(inst, traj)
    sum_sq = 0.0
    depth_max = 0.0
    energy = 0.0
    loop = f.loop
    comp = fmu.component
    do_step, get_real = loop.do_step, loop.get_real
    vr_buf = (ctypes.c_uint * len(vrs))(*vrs)
    out = (ctypes.c_double * len(vrs))()
    for k in range(n):
        status = do_step(comp, k * h, h, 1)
        if status > 1:
            _failed("fmi2DoStep", status)
        if rec:
            rec((k + 1) * h)
        _failed("fmi2GetReal", get_real(comp, vr_buf, 4, out))
        x, y, z, u_r = out
        e = -(x - x0) * spsi + (y - y0) * cpsi  # positive to starboard of the start track
        sum_sq += e * e
        depth_max = max(depth_max, abs(z - z0))
        energy += abs(thrust * u_r) * h
    return {"completed": True, "time_to_complete": n * h, "cross_track_rmse": math.sqrt(sum_sq / n),
            "max_depth_error": depth_max, "energy": energy}
