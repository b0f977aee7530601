"""Hardening 3: memory. Every FMU in dist, driven by a C master (hardening/fmu_driver.c).

- 10 000 instantiate / initialise / step / free cycles keep the resident set flat.
- 10 000 load / instantiate / step / free / unload (dlopen ... dlclose) cycles keep it flat too,
  as fmpy's simulate_fmu in a loop does (before issue 15: +46 KiB per cycle for AUVPlant,
  +80 KiB for AUVMission: the model table and the per-type cache of every load were lost at
  dlclose; the layer's unload hook now frees them).
- FMU states the master never frees are freed by fmi2FreeInstance (before: 129 to 5700 bytes
  per cycle).
- valgrind memcheck over a full session (CS: instantiate, initialise, 100 steps, FMU state
  get/overwrite/set, serialise, deserialise (also a truncated one), terminate, reset, free;
  ME: 100 explicit-Euler steps through the ME functions, FMU state, free) reports no invalid
  access and no leak.

The leak criterion is valgrind's "definitely lost" and "indirectly lost", not "still
reachable": Rust's std and the FMU's per-type cache (GUID, value-reference index, filled by
the first fmi2Instantiate) keep process-lifetime allocations that are still pointed to when
the process ends; the library is never dlclose'd.
"""

from __future__ import annotations

import re
import subprocess

import pytest

from hardening.fmi2c import dist_fmus
from hardening.native import Unpacked, build_driver, ensure_tool

CYCLES = 10_000
# Growth allowed over 10 000 cycles after a 1 000-cycle warm-up. A leak of 27 bytes or more per
# cycle exceeds it; below that, glibc may keep a few freed pages mapped. Measured here: 0 KiB.
RSS_BOUND_KIB = 256


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    return build_driver(tmp_path_factory.mktemp("driver"))


def fmus():
    import os
    from pathlib import Path
    dist = os.environ.get("AUV_FMU_DIST")
    return dist_fmus(Path(dist)) if dist else []


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_instantiate_free_cycles_keep_rss_flat(driver, fmu, tmp_path):
    u = Unpacked(fmu, tmp_path)
    p = subprocess.run([str(driver), *u.args("cycles", CYCLES)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    m = re.search(r"rss_kib_before=(\d+) rss_kib_after=(\d+)", p.stdout)
    before, after = int(m.group(1)), int(m.group(2))
    print(f"{fmu.stem}: VmRSS {before} KiB after warm-up, {after} KiB after {CYCLES} cycles")
    assert after - before <= RSS_BOUND_KIB, f"VmRSS grew by {after - before} KiB over {CYCLES} cycles"


LOAD_CYCLES = 10_000
# The issue asks for <= 1 KiB per cycle; RSS_BOUND_KIB over 10 000 cycles is 26 bytes per cycle.


def rss_growth(driver, fmu, tmp_path, mode: str, cycles: int) -> int:
    u = Unpacked(fmu, tmp_path)
    p = subprocess.run([str(driver), *u.args(mode, cycles)], capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    m = re.search(r"rss_kib_before=(\d+) rss_kib_after=(\d+)", p.stdout)
    before, after = int(m.group(1)), int(m.group(2))
    print(f"{fmu.stem} {mode}: VmRSS {before} KiB after warm-up, {after} KiB after {cycles} cycles")
    return after - before


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_load_unload_cycles_keep_rss_flat(driver, fmu, tmp_path):
    grown = rss_growth(driver, fmu, tmp_path, "loads", LOAD_CYCLES)
    assert grown <= RSS_BOUND_KIB, f"VmRSS grew by {grown} KiB over {LOAD_CYCLES} load/unload cycles"


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_states_never_freed_by_the_master_are_freed_with_the_instance(driver, fmu, tmp_path):
    grown = rss_growth(driver, fmu, tmp_path, "unfreed-states", CYCLES)
    assert grown <= RSS_BOUND_KIB, f"VmRSS grew by {grown} KiB over {CYCLES} cycles with unfreed states"


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_valgrind_memcheck_full_session(driver, fmu, tmp_path):
    valgrind = ensure_tool("valgrind", "valgrind")
    u = Unpacked(fmu, tmp_path)
    cmd = [valgrind, "--tool=memcheck", "--leak-check=full", "--show-leak-kinds=definite,indirect",
           "--errors-for-leak-kinds=definite,indirect", "--track-origins=yes", "--error-exitcode=99",
           str(driver), *u.args("session", u.info.n_states if u.info.me else 0)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    log = p.stderr
    assert "session: ok" in p.stdout, p.stdout + log[-4000:]
    summary = re.search(r"ERROR SUMMARY: (\d+) errors", log)
    assert summary and summary.group(1) == "0", log[-6000:]
    # With no leak at all valgrind prints "All heap blocks were freed"; else the two counts.
    for kind in ("definitely lost", "indirectly lost"):
        m = re.search(kind + r": ([\d,]+) bytes", log)
        assert m is None or m.group(1) == "0", f"{kind}: {m.group(1)} bytes\n{log[-6000:]}"
    assert p.returncode == 0, log[-6000:]
    print(f"{fmu.stem}: " + " | ".join(re.findall(r"(?:definitely|indirectly) lost: [^\n]*|ERROR SUMMARY: [^(]*", log)))
