"""Every benchmark of the project in one go, then one table: `python benchmarks/run_all.py`.

1. `cargo bench --bench plant` and `cargo bench --bench mission` (criterion; native Rust);
2. benchmarks/fmpy_dostep.py (doStep under fmpy, AUVPlant vs Trivial, and a 1-hour simulate_fmu);
3. benchmarks/numpy_plant.py (the plant in numpy, checked against the CLI, vs native);
4. benchmarks/campaign_scaling.py (Dask campaign throughput; --quick unless --full);
5. instruction counts per step under `valgrind --tool=callgrind` (examples/step_cost.rs: each
   case at two step counts, the difference of the totals over the difference of the counts,
   so that the set-up cancels), and per FMI call of the binaries in dist/ driven by
   benchmarks/fmi_step_cost.c (the fmpy loops in C), printed beside the times. They do not move with the
   machine's load: a regression shows in them where a timing would drown in noise.

Ratios are always against a baseline measured in the same run. The machine's load average is
printed before and after: on the shared 2-core machine, numbers taken under load are slower
and the 2-worker speed-up shrinks.

    .venv/bin/python benchmarks/run_all.py [--full] [--skip-cargo] [--skip-campaign] [--skip-ir]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import fmpy_dostep  # noqa: E402
import numpy_plant  # noqa: E402

UNITS = {"ps": 1e-12, "ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}
TIME = re.compile(r"time:\s+\[\S+ \S+ (\S+) (\S+) \S+ \S+\]")


def criterion(bench: str) -> dict[str, float]:
    """{benchmark name: median estimate in s} from `cargo bench --bench NAME` output."""
    out = subprocess.run(["cargo", "bench", "--bench", bench], cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    print(out)
    res, name = {}, None
    for line in out.splitlines():
        m = TIME.search(line)
        head = line.split("time:")[0].strip()
        if head and not line.startswith(("Benchmarking", "Found", " ", "mission:")):
            name = head
        if m and name:
            res[name] = float(m.group(1)) * UNITS[m.group(2)]
            name = None
    return res


COLLECTED = re.compile(r"Collected : (\d+)")
# examples/step_cost.rs cases: (case, the two step counts, what one step is).
IR_CASES = [
    ("baseline", 1000, 3000, "bare RK4 step, linear 13-state"),
    ("derivative", 1000, 3000, "Plant::derivative, 60 m (clamp, hold, derivative)"),
    ("derivative-held", 1000, 3000, "Plant::derivative_held, 60 m (one RK4 stage)"),
    ("rk4", 1000, 3000, "plant RK4 step, 60 m, commands clamped once per step"),
    ("rk4-held", 1000, 3000, "plant RK4 step, 60 m, commands held (Simulator)"),
    ("advance-deep", 1000, 3000, "Simulator::advance(0.01), 60 m"),
    ("advance-surface", 500, 1500, "Simulator::advance(0.01), from rest with the CB at z = 0"),
    ("advance-float", 500, 1500, "Simulator::advance(0.01), at rest at the float (default start)"),
    ("autopilot", 1000, 3000, "Autopilot::step (Conventional)"),
    ("mission", 200, 600, "AUVMission control step (5 RK4 + autopilot + guidance)"),
]


def instructions() -> dict[str, float]:
    """{case: instructions per step} of examples/step_cost.rs under callgrind; empty without
    valgrind."""
    if shutil.which("valgrind") is None:
        print("valgrind not found: no instruction counts\n")
        return {}
    subprocess.run(["cargo", "build", "--release", "--example", "step_cost"], cwd=ROOT, check=True,
                   capture_output=True)
    exe = ROOT / "target" / "release" / "examples" / "step_cost"

    def total(case: str, n: int) -> int:
        err = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", str(exe), case,
                              str(n)], check=True, capture_output=True, text=True).stderr
        return int(COLLECTED.search(err).group(1))

    res = {}
    print("instructions per step (callgrind, difference of two runs):")
    for case, a, b, what in IR_CASES:
        res[case] = (total(case, b) - total(case, a)) / (b - a)
        print(f"  {case:<16} {res[case]:9.0f}  {what}")
    print()
    return res


def fmi_instructions(dist: Path) -> dict[str, float]:
    """{loop: instructions per call} of AUVPlant's and Trivial's binaries in dist/ driven by
    benchmarks/fmi_step_cost.c (a master in C, the fmpy loops without fmpy) under callgrind,
    each at two step counts as in `instructions`; empty without valgrind or gcc."""
    import tempfile
    import zipfile

    from fmpy import read_model_description

    if shutil.which("valgrind") is None or shutil.which("gcc") is None:
        print("valgrind or gcc not found: no instruction counts of the FMI calls\n")
        return {}
    exe = ROOT / "target" / "fmi_step_cost"
    exe.parent.mkdir(exist_ok=True)
    subprocess.run(["gcc", "-O2", "-o", str(exe), str(ROOT / "benchmarks" / "fmi_step_cost.c"), "-ldl"],
                   check=True)
    res = {}
    with tempfile.TemporaryDirectory(prefix="auvfmu-ir-") as tmp:
        def fmu(name: str):
            d = Path(tmp) / name
            zipfile.ZipFile(dist / f"{name}.fmu").extractall(d)
            md = read_model_description(str(d / "modelDescription.xml"))
            vr = {v.name: v.valueReference for v in md.modelVariables}
            so = d / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"
            return [str(so), md.guid, (d / "resources").as_uri()], vr

        plant, pv = fmu("AUVPlant")
        trivial, tv = fmu("Trivial")
        outs = ",".join(str(pv[n]) for n in fmpy_dostep.PLANT_OUTPUTS)
        trim = (",".join(str(pv[n]) for n in ("trim.n_prop", "trim.delta_s", "trim.delta_r")) + ":"
                + ",".join(str(pv[n]) for n in ("n_prop", "delta_s1", "delta_s2", "delta_r1", "delta_r2")))
        deep = [f"{pv['start_floating']}=0,{pv['start_at_trim']}=1", f"{pv['z0']}=30", trim]
        cases = [("Trivial", trivial, ["-", "-", "-"], ",".join([str(tv["y"])] * 12)),
                 ("AUVPlant deep", plant, deep, outs),
                 ("AUVPlant surface", plant, ["-", "-", "-"], outs)]

        def total(args: list[str], n: int) -> int:
            err = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", str(exe),
                                  *args[:3], str(n), *args[3:]], check=True, capture_output=True, text=True).stderr
            return int(COLLECTED.search(err).group(1))

        print("instructions per FMI call (callgrind, benchmarks/fmi_step_cost.c):")
        for label, base, pre, get in cases:
            for loop, vrs in (("doStep", "-"), ("doStep + getReal(12)", get)):
                args = [*base, vrs, *pre]
                a, b = (500, 1500) if "surface" in label else (1000, 3000)
                res[f"{loop}, {label}"] = (total(args, b) - total(args, a)) / (b - a)
                print(f"  {label:<17} {loop:<21} {res[f'{loop}, {label}']:9.0f}")
    print()
    return res


def fmt(t: float) -> str:
    for unit, f in (("s", 1.0), ("ms", 1e-3), ("us", 1e-6), ("ns", 1e-9)):
        if t >= f:
            return f"{t / f:.3g} {unit}"
    return f"{t:.3g} s"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="full campaign sweeps and the 1000-run target")
    ap.add_argument("--skip-cargo", action="store_true")
    ap.add_argument("--skip-campaign", action="store_true")
    ap.add_argument("--skip-ir", action="store_true", help="no callgrind instruction counts")
    a = ap.parse_args(argv)
    load0 = os.getloadavg()
    print(f"load average before: {load0[0]:.2f} {load0[1]:.2f} {load0[2]:.2f} ({os.cpu_count()} cores)\n")

    ir = {} if a.skip_ir else instructions()
    rows = []  # (benchmark, time, ratio, baseline, instructions per step)
    if not a.skip_cargo:
        plant = criterion("plant")
        mission = criterion("mission")
        base = plant.get("baseline rk4 step, linear 13-state")
        rk4 = plant.get("plant rk4 step 0.01 s")
        rows.append(("plant derivative (one evaluation)", plant.get("plant derivative"), None, "", None))
        rows.append(("plant RK4 step 0.01 s", rk4, rk4 / base if base and rk4 else None, "linear 13-state RK4",
                     None))
        for label, key, case in [
                ("plant RK4 step, commands clamped once", "plant rk4 step 0.01 s, commands clamped once", "rk4"),
                ("plant RK4 step, held (Simulator), 60 m",
                 "plant rk4 step 0.01 s, commands held (Simulator), 60 m", "rk4-held"),
                ("plant RK4 step, held (Simulator), awash",
                 "plant rk4 step 0.01 s, commands held (Simulator), awash (z = 0.1 m)", None)]:
            t = plant.get(key)
            rows.append((label, t, t / base if base and t else None, "linear 13-state RK4", ir.get(case)))
        rows.append(("baseline: RK4 step, linear 13-state", base, 1.0, "", ir.get("baseline")))
        mb = mission.get("baseline: plant rk4 step 0.01 s")
        for k in ("autopilot step (Conventional)", "autopilot step (Smc)"):
            rows.append((k, mission.get(k), mission[k] / mb if mb and k in mission else None, "plant RK4 step",
                         ir.get("autopilot") if "Conventional" in k else None))
        m = mission.get("mission/lawnmower 3600 s (Conventional)")
        if m:
            rows.append(("mission 3600 s in-process (72 000 control steps)", m, m / (360000 * mb) if mb else None,
                         "360 000 plant RK4 steps", None))
            rows.append(("  per control step (5 RK4 + autopilot + guidance)", m / 72000, None, "",
                         ir.get("mission")))
        rows.append(("baseline (mission bench): plant RK4 step", mb, 1.0, "", None))
    for case, label in [("advance-deep", "Simulator::advance(0.01), 60 m"),
                        ("advance-surface", "Simulator::advance(0.01), from rest at z = 0"),
                        ("advance-float", "Simulator::advance(0.01), at rest at the float")]:
        if case in ir:
            rows.append((label, None, None, "", ir[case]))

    dist = Path(os.environ.get("AUV_FMU_DIST", ROOT / "dist"))
    fir = {} if a.skip_ir else fmi_instructions(dist)
    fm = fmpy_dostep.measure(dist)
    fmpy_dostep.report(fm)
    print()
    for label, tp, tt, ratio in fm["table"]:
        # label: "doStep, deep" -> the C master's "doStep, AUVPlant deep"
        loop, where = label.rsplit(", ", 1)
        ir_p, ir_t = fir.get(f"{loop}, AUVPlant {where}"), fir.get(f"{loop}, Trivial")
        base = f"Trivial {fmt(tt)}" + (f" ({ir_t:.0f} instructions)" if ir_t else "")
        rows.append((f"fmpy {label}: AUVPlant", tp, ratio, base, ir_p))
    what, wall = fm["mission"]
    rows.append((f"simulate_fmu 3600 s, output 0.1 s ({what.split(',')[0]})", wall, None, "", None))

    npr = numpy_plant.measure()
    numpy_plant.report(npr)
    print()
    rows.append(("numpy plant, per simulated second", npr["numpy_s_per_s"], npr["ratio"], "native CLI", None))
    rows.append(("native plant (CLI), per simulated second", npr["native_s_per_s"], 1.0, "", None))
    if not a.skip_cargo and rk4:
        # The same work as numpy's loop: 100 bare RK4 steps of 0.01 s per simulated second.
        rows.append(("numpy plant vs criterion's plant RK4 step x 100", npr["numpy_s_per_s"],
                     npr["numpy_s_per_s"] / (100 * rk4), f"100 x {fmt(rk4)}", None))

    if not a.skip_campaign:
        args = [] if a.full else ["--quick", "--runs", "100", "--target", "0"]
        subprocess.run([sys.executable, str(ROOT / "benchmarks" / "campaign_scaling.py"), *args], cwd=ROOT,
                       check=True)
        print()

    load1 = os.getloadavg()
    print(f"{'benchmark':<58} {'time':>10} {'ratio':>8} {'instr/step':>10}  baseline")
    for name, t, ratio, base, instr in rows:
        ts = fmt(t) if t else "-"
        rs = f"{ratio:.2f}" if ratio is not None and ratio < 100 else (f"{ratio:.0f}" if ratio else "")
        irs = f"{instr:.0f}" if instr else ""
        print(f"{name:<58} {ts:>10} {rs:>8} {irs:>10}  {base}")
    print(f"\nload average after: {load1[0]:.2f} {load1[1]:.2f} {load1[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
