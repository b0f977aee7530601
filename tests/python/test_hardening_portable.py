"""Hardening 6: the shipped shared libraries load on glibc 2.17 and later, and export only
the FMI functions.

`cargo xtask dist` builds them with cargo-zigbuild for x86_64-unknown-linux-gnu.2.17
(packaging/src/package.rs, `build_portable`); if that fails it falls back to a host build
with a loud message, and the glibc test below fails. Checked on the .so inside each FMU in
dist, with binutils:
- `objdump -T`: no GLIBC_ symbol version newer than 2.17;
- `nm -D --defined-only`: only `fmi2*` functions are exported (no Rust symbols);
- `readelf -d`: NEEDED is a subset of libc, libm, libdl, libpthread, ld-linux-x86-64
  (no libgcc_s: zig links its unwinder statically, so panics are still caught inside);
- the unwinder is in the binary (panic = "unwind" needs it): unwind tables and LLVM's
  libunwind compiled in (a structural check: no FMI call panics by design).
"""

from __future__ import annotations

import os
import re
import subprocess
import zipfile
from pathlib import Path

import pytest

from hardening.fmi2c import dist_fmus
from hardening.native import ensure_tool

ALLOWED_NEEDED = {"libc.so.6", "libm.so.6", "libdl.so.2", "libpthread.so.0", "ld-linux-x86-64.so.2"}
GLIBC_MAX = (2, 17)


def fmus():
    dist = os.environ.get("AUV_FMU_DIST")
    return dist_fmus(Path(dist)) if dist else []


@pytest.fixture(params=fmus(), ids=lambda p: p.stem)
def so(request, tmp_path):
    fmu = request.param
    with zipfile.ZipFile(fmu) as zf:
        name = f"binaries/linux64/{fmu.stem}.so"
        zf.extract(name, tmp_path)
    return tmp_path / name


def tool(name, *args):
    ensure_tool(name, "binutils")
    return subprocess.run([name, *args], capture_output=True, text=True, check=True).stdout


def test_needs_no_glibc_newer_than_2_17(so):
    versions = set(re.findall(r"GLIBC_(\d+)\.(\d+)(?:\.(\d+))?", tool("objdump", "-T", str(so))))
    newer = sorted({f"GLIBC_{a}.{b}" + (f".{c}" if c else "") for a, b, c in versions if (int(a), int(b)) > GLIBC_MAX})
    assert not newer, (f"{so.name} needs {newer}: not built for glibc 2.17 (did the cargo-zigbuild build of "
                       "`cargo xtask dist` fall back to a host build? see its output)")


def test_exports_only_fmi2_functions(so):
    lines = tool("nm", "-D", "--defined-only", str(so)).splitlines()
    symbols = [line.split()[-1] for line in lines if line.strip()]
    others = [s for s in symbols if not s.startswith("fmi2")]
    assert not others, f"{so.name} exports non-FMI symbols: {others[:20]}"
    assert "fmi2DoStep" in symbols and "fmi2Instantiate" in symbols


def test_needed_libraries_are_only_the_c_runtime(so):
    needed = set(re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", tool("readelf", "-d", str(so))))
    assert needed <= ALLOWED_NEEDED, f"{so.name} needs {sorted(needed - ALLOWED_NEEDED)}"


def test_unwinder_is_linked_in_so_panics_are_caught(so):
    """Structural only (the binary is stripped, and no FMI call panics by design): the .so has
    unwind tables and LLVM's libunwind compiled in (its messages are in .rodata), or imports
    the unwinder from libgcc_s (a host build; then the NEEDED test fails)."""
    sections = tool("readelf", "-S", "-W", str(so))
    assert ".eh_frame_hdr" in sections and ".eh_frame" in sections
    data = so.read_bytes()
    static_unwinder = b"libunwind: " in data and b"_Unwind_Resume" in data
    imported = re.search(r" U _Unwind_RaiseException", tool("nm", "-D", str(so)))
    assert static_unwinder or imported, f"{so.name} has no unwinder: a panic could not be caught"
