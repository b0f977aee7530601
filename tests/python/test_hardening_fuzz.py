"""Hardening 1: random FMI call sequences against every FMU in dist.

Each FMU gets AUV_FUZZ_CALLS random calls (default 100 000) split over fresh child processes
(hardening/fuzz_driver.py, 2 at a time), so a crash kills only a child and shows as its exit
signal, and a hang as its timeout. The seed is fixed (AUV_FUZZ_SEED, default below) and
printed; a failing child's report (the property broken, the last calls) is shown, and a
crashed or hung child is replayed with --trace to show the calls before it died.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from hardening.fmi2c import dist_fmus

DRIVER = Path(__file__).parent / "hardening" / "fuzz_driver.py"
SEED = int(os.environ.get("AUV_FUZZ_SEED", "20250613"))
CALLS = int(os.environ.get("AUV_FUZZ_CALLS", "100000"))
CHUNKS = 8
TIMEOUT = 30.0  # s per child; a child normally needs 1-2 s for its 12 500 calls


def _fmus():
    dist = os.environ.get("AUV_FUZZ_DIST") or os.environ.get("AUV_FMU_DIST")
    return dist_fmus(Path(dist)) if dist else []


def run_child(fmu: Path, others: list[Path], seed: int, calls: int, trace: bool = False):
    cmd = [sys.executable, str(DRIVER), str(fmu), "--seed", str(seed), "--calls", str(calls),
           "--foreign", *map(str, others)] + (["--trace"] if trace else [])
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT, errors="replace")
        return p.returncode, p.stdout, p.stderr
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        err = e.stderr.decode(errors="replace") if isinstance(e.stderr, bytes) else (e.stderr or "")
        return None, out, err


def describe(code) -> str:
    if code is None:
        return f"hung (no exit within {TIMEOUT:.0f} s)"
    if code < 0:
        return f"killed by signal {signal.Signals(-code).name}"
    return f"exit code {code}"


@pytest.mark.parametrize("fmu", _fmus(), ids=lambda p: p.stem)
def test_random_call_sequences(fmu, dist_dir):
    others = [p for p in dist_fmus(dist_dir) if p != fmu]
    seeds = [SEED * 100 + i for i in range(CHUNKS)]
    per_child = -(-CALLS // CHUNKS)
    print(f"\nfuzz {fmu.stem}: seed {SEED}, {CHUNKS} children x {per_child} calls")
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(lambda s: (s, *run_child(fmu, others, s, per_child)), seeds))
    failures = []
    replayed = False
    for seed, code, out, err in results:
        if code == 0:
            print("   ", out.strip().splitlines()[-1])
            continue
        report = [f"child seed {seed} ({fmu.stem}): {describe(code)}", out[-6000:], err[-3000:]]
        if (code is None or code < 0) and not replayed:
            replayed = True  # one replay is enough to show the calls, and a hang costs TIMEOUT
            # Replay the same seed with every call written to stderr before it is made.
            _, _, trace = run_child(fmu, others, seed, per_child, trace=True)
            tail = trace.strip().splitlines()[-25:]
            report.append("replay with --trace, last calls before the crash/hang:\n    " + "\n    ".join(tail))
        report.append(f"reproduce: {sys.executable} {DRIVER} {fmu} --seed {seed} --calls {per_child} "
                      f"--foreign {' '.join(map(str, others))} --trace")
        failures.append("\n".join(report))
    assert not failures, f"fuzz seed {SEED}:\n" + "\n\n".join(failures)


def test_dist_has_fmus_to_fuzz(dist_dir):
    assert dist_fmus(dist_dir), f"no FMUs in {dist_dir}"
