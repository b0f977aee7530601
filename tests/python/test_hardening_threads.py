"""Hardening 4: instances are independent across threads.

64 instances of each FMU in dist are stepped at the same time in 64 pthreads (a barrier
releases them together; 200 steps each, each instance with its own inputs), then the same 64
runs one after another in one thread: every output at every step must be bit-identical
(memcmp). Any global mutable state in the FMI layer or a model (a shared cache, a shared
random generator, a static buffer) would make parallel runs interfere and differ.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from hardening.fmi2c import dist_fmus
from hardening.native import Unpacked, build_driver

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def driver(tmp_path_factory):
    return build_driver(tmp_path_factory.mktemp("driver"))


def fmus():
    dist = os.environ.get("AUV_FMU_DIST")
    return dist_fmus(Path(dist)) if dist else []


@pytest.mark.parametrize("fmu", fmus(), ids=lambda p: p.stem)
def test_64_parallel_instances_match_serial_runs_bit_for_bit(driver, fmu, tmp_path):
    u = Unpacked(fmu, tmp_path)
    p = subprocess.run([str(driver), *u.args("threads", 64)], capture_output=True, text=True, timeout=300)
    print(p.stdout.strip())
    assert p.returncode == 0, p.stdout + p.stderr
    assert "0 differ between parallel and serial" in p.stdout


def test_fmi_layer_has_no_mutable_statics():
    """A grep-level guard (weak; the parallel test above is the proof): no `static mut`, and
    the only statics of the layer are its per-type caches (OnceLock-based TypeCache)."""
    offenders = []
    for path in list((REPO / "fmi2" / "src").glob("*.rs")) + list((REPO / "fmus").glob("*/src/*.rs")):
        for n, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("//")[0]
            if "static mut" in code or "thread_local!" in code:
                offenders.append(f"{path.relative_to(REPO)}:{n}: {line.strip()}")
    assert not offenders, "\n".join(offenders)
