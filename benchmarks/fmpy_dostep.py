"""Cost of one Co-Simulation doStep of AUVPlant under fmpy, against Trivial.fmu in the same run.

Both FMUs are driven by the same `FMU2Slave` loop (instantiate, setupExperiment, initialise,
then `steps` calls of doStep with communication points k * h). Two loops:
- doStep only;
- doStep + one getReal of 12 outputs (AUVPlant: x y z phi theta psi u v w p q r; Trivial has
  one output, so its getReal asks for `y` 12 times: the same call with the same array sizes).
The ratio AUVPlant/Trivial is what the plant's physics costs over fmpy + the FMI layer.
AUVPlant runs twice, since its cost depends on where the vehicle is (MODEL.md 12):
- deep: start_floating = false, start_at_trim at z0 = 30 m, the trim commands held (level
  flight in deep water: one depth comparison decides the free surface is out of reach);
- surface: the default start, floating at rest at the surface, no commands (the hull's
  station quadrature runs in every stage).

Then a 1-hour run through fmpy's `simulate_fmu`, output every 0.1 s: AUVMission if
dist/AUVMission.fmu exists (the standard survey geometry with 30 legs, so still flying at
3600 s), else AUVPlant open loop
for 3600 s from trim with the trim commands held (a stand-in: same plant cost per step, no
controller).

    python benchmarks/fmpy_dostep.py [--dist dist] [--steps 50000] [--h 0.01] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

ROOT = Path(__file__).resolve().parent.parent
PLANT_OUTPUTS = ["x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r"]


class Slave:
    """One FMU2Slave instance, initialised, with value references by name."""

    def __init__(self, path: Path, name: str = "bench", start: dict | None = None):
        self.md = read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.unzip = extract(str(path))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        for name_, value in (start or {}).items():
            if isinstance(value, bool):
                self.fmu.setBoolean([self.vr[name_]], [value])
            else:
                self.fmu.setReal([self.vr[name_]], [value])
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.unzip, ignore_errors=True)


def feed_plant_trim(s: Slave) -> None:
    """AUVPlant starts at trim; hold the trim commands so the run stays near level flight."""
    g = s.fmu.getReal([s.vr["trim.n_prop"], s.vr["trim.delta_s"], s.vr["trim.delta_r"]])
    s.fmu.setReal([s.vr[n] for n in ("n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2")],
                  [g[0], g[1], g[1], g[2], g[2]])


DEEP_START = {"start_floating": False, "start_at_trim": True, "z0": 30.0}


def time_loop(path: Path, steps: int, h: float, outputs: list[str] | None, plant: str | None) -> float:
    """Seconds per doStep (+ getReal of `outputs` if given) over `steps` steps; `plant` is
    "deep" or "surface" for AUVPlant (see the module's doc), None for Trivial."""
    s = Slave(path, start=DEEP_START if plant == "deep" else None)
    try:
        if plant == "deep":
            feed_plant_trim(s)
        do_step = s.fmu.doStep
        vrs = [s.vr[n] for n in outputs] if outputs else None
        get = s.fmu.getReal
        t0 = time.perf_counter()
        if vrs is None:
            for k in range(steps):
                do_step(k * h, h)
        else:
            for k in range(steps):
                do_step(k * h, h)
                get(vrs)
        return (time.perf_counter() - t0) / steps
    finally:
        s.close()


def best(f, repeats: int) -> float:
    return min(f() for _ in range(repeats))


def dostep_table(dist: Path, steps: int, h: float, repeats: int) -> list[tuple[str, float, float, float]]:
    """[(loop, AUVPlant s/step, Trivial s/step, ratio)], each the best of `repeats`, the FMUs
    interleaved so that a change of load hits all of them; AUVPlant deep and at the surface."""
    plant, trivial = dist / "AUVPlant.fmu", dist / "Trivial.fmu"
    rows = []
    for label, outs_p, outs_t in [("doStep", None, None),
                                  ("doStep + getReal(12)", PLANT_OUTPUTS, ["y"] * 12)]:
        tp = {"deep": [], "surface": []}
        tt = []
        for _ in range(repeats):
            for where in tp:
                tp[where].append(time_loop(plant, steps, h, outs_p, plant=where))
            tt.append(time_loop(trivial, steps, h, outs_t, plant=None))
        for where, times in tp.items():
            rows.append((f"{label}, {where}", min(times), min(tt), min(times) / min(tt)))
    return rows


def one_hour(dist: Path) -> tuple[str, float]:
    """(what ran, wall seconds) of a 3600 s simulate_fmu run with output every 0.1 s."""
    mission = dist / "AUVMission.fmu"
    if mission.exists():
        # The standard survey geometry with 30 legs instead of 6 (~4000 s), so that the vehicle
        # is still surveying at 3600 s (as benches/mission.rs; after completion AUVMission
        # freezes its metrics and no longer flies the autopilot).
        t0 = time.perf_counter()
        r = simulate_fmu(str(mission), fmi_type="CoSimulation", stop_time=3600.0, output_interval=0.1,
                         start_values={"lawnmower.legs": 30})
        wall = time.perf_counter() - t0
        done = bool(r["mission_complete"][-1]) if "mission_complete" in r.dtype.names else None
        return (f"AUVMission, lawnmower of 30 x 200 m legs, 3600 s (complete at the end: {done}), "
                f"{len(r)} output rows"), wall
    # AUVMission not built yet: AUVPlant open loop from trim with the trim commands held, the
    # same plant cost per internal step (no controller, no guidance).
    path = dist / "AUVPlant.fmu"
    s = Slave(path)
    g = s.fmu.getReal([s.vr["trim.n_prop"], s.vr["trim.delta_s"], s.vr["trim.delta_r"]])
    s.close()
    names = ["n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2",
             "current_north", "current_east", "current_down"]
    inputs = np.array([(0.0, g[0], g[1], g[1], g[2], g[2], 0.0, 0.0, 0.0)],
                      dtype=[("time", float)] + [(n, float) for n in names])
    t0 = time.perf_counter()
    simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=3600.0, output_interval=0.1,
                 input=inputs, output=PLANT_OUTPUTS)
    return "AUVPlant open loop (AUVMission.fmu not in dist), trim commands, 3600 s", time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dist", type=Path, default=Path(os.environ.get("AUV_FMU_DIST", ROOT / "dist")))
    ap.add_argument("--steps", type=int, default=50000)
    ap.add_argument("--h", type=float, default=0.01, help="communication step, s (0.01 = one RK4 step)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--no-mission", action="store_true", help="skip the 1-hour simulate_fmu run")
    a = ap.parse_args(argv)
    report(measure(a.dist, a.steps, a.h, a.repeats, not a.no_mission))
    return 0


def measure(dist: Path, steps: int = 50000, h: float = 0.01, repeats: int = 5, mission: bool = True) -> dict:
    r = {"steps": steps, "h": h, "repeats": repeats, "table": dostep_table(dist, steps, h, repeats)}
    if mission:
        r["mission"] = one_hour(dist)
    return r


def report(r: dict) -> None:
    print(f"fmpy FMU2Slave loop, {r['steps']} steps of {r['h']} s, best of {r['repeats']}:")
    print(f"  {'loop':<31} {'AUVPlant':>12} {'Trivial':>12} {'ratio':>7}")
    for label, tp, tt, ratio in r["table"]:
        print(f"  {label:<31} {tp * 1e6:9.2f} us {tt * 1e6:9.2f} us {ratio:7.2f}")
    if "mission" in r:
        what, wall = r["mission"]
        print(f"simulate_fmu, output every 0.1 s: {what}: {wall:.2f} s wall ({3600 / wall:.0f}x real time)")


if __name__ == "__main__":
    sys.exit(main())
