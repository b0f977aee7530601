"""Hardening 5: coverage-guided fuzzing (libFuzzer via libfuzzer-sys) of the state
deserialiser and the value-reference dispatch, in-process on the FMU crates' exports.

The targets live in fuzz/ (a cargo-fuzz layout, its own workspace). CI builds them on the
stable toolchain with the sanitizer-coverage flags cargo-fuzz would pass (no nightly, no
cargo-fuzz install, no AddressSanitizer: the code under test is safe Rust behind one checked
unsafe layer) and runs each for AUV_COVFUZZ_SECONDS (default 6; the four state deserialisers
AUV_COVFUZZ_STATE_SECONDS, default 20, since they keep finding new paths longer) with a fixed
seed from an empty corpus plus the inputs that found a defect before (fuzz/regressions/<target>/,
read as seeds: each is run first). Long runs with ASan: see the README section "Reliability".
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
FUZZ = REPO / "fuzz"
TARGET_DIR = REPO / "target" / "fuzz"
# Inputs that once crashed or hung a target (e.g. an endless matrix exponential in the
# autopilot's design on a crafted state), replayed as seeds.
REGRESSIONS = FUZZ / "regressions"
TRIPLE = "x86_64-unknown-linux-gnu"
SECONDS = int(os.environ.get("AUV_COVFUZZ_SECONDS", "6"))
# The deserialisers have the most paths to find (every field of every model's state): longer.
STATE_SECONDS = int(os.environ.get("AUV_COVFUZZ_STATE_SECONDS", "20"))
SEED = int(os.environ.get("AUV_FUZZ_SEED", "20250613")) % 2**31
TARGETS = ["deserialize_state_plant", "deserialize_state_autopilot", "deserialize_state_mission",
           "deserialize_state_trivial", "value_refs_plant", "value_refs_trivial"]
RUSTFLAGS = " ".join([
    "-Cpasses=sancov-module", "-Cllvm-args=-sanitizer-coverage-level=4",
    "-Cllvm-args=-sanitizer-coverage-inline-8bit-counters", "-Cllvm-args=-sanitizer-coverage-pc-table",
    "-Cllvm-args=-sanitizer-coverage-trace-compares", "--cfg", "fuzzing", "-Cdebug-assertions", "-Coverflow-checks",
])


@pytest.fixture(scope="module")
def fuzz_bins():
    env = dict(os.environ, CARGO_TARGET_DIR=str(TARGET_DIR), RUSTFLAGS=RUSTFLAGS)
    subprocess.run(["cargo", "build", "--release", "--locked", "--bins", "--target", TRIPLE], cwd=FUZZ, env=env,
                   check=True)
    return TARGET_DIR / TRIPLE / "release"


@pytest.mark.parametrize("target", TARGETS)
def test_coverage_guided_fuzz_short_run(fuzz_bins, target, tmp_path):
    corpus, artifacts = tmp_path / "corpus", tmp_path / "artifacts"
    corpus.mkdir()
    artifacts.mkdir()
    seconds = STATE_SECONDS if target.startswith("deserialize_state") else SECONDS
    cmd = [str(fuzz_bins / target), f"-max_total_time={seconds}", f"-seed={SEED}", "-max_len=1024",
           "-timeout=10", "-rss_limit_mb=1024", f"-artifact_prefix={artifacts}/", str(corpus)]
    if (REGRESSIONS / target).is_dir():
        cmd.append(str(REGRESSIONS / target))
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=seconds + 120, errors="replace")
    done = [line for line in p.stderr.splitlines() if "DONE" in line]
    print(f"{target}: {done[-1] if done else '(no DONE line)'}")
    if p.returncode == 0:
        # A clean exit proves nothing unless the fuzzer really ran: libFuzzer's last line is
        # "#<executions> DONE cov: ...".
        assert done, f"{target}: libFuzzer ended without its DONE line:\n{p.stderr[-2000:]}"
        executions = int(done[-1].split()[0].lstrip("#"))
        assert executions >= 1000, f"{target}: only {executions} inputs executed in {seconds} s"
    if p.returncode != 0:
        crashes = sorted(artifacts.iterdir())
        keep = REPO / "target" / "fuzz-artifacts"
        keep.mkdir(parents=True, exist_ok=True)
        kept = []
        for c in crashes:
            dest = keep / f"{target}-{c.name}"
            dest.write_bytes(c.read_bytes())
            kept.append(dest)
        panic = [line for line in p.stderr.splitlines() if "panicked" in line or "NaN" in line or "returned" in line]
        pytest.fail(f"{target} (seed {SEED}) found a failure:\n" + "\n".join(panic[:6]) +
                    f"\nreproduce: {fuzz_bins / target} {' '.join(map(str, kept))}\n" + p.stderr[-3000:])
