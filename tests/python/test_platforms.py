"""Every FMU carries linux64, win64 and darwin64 binaries, and each is checked where it can be:

- linux64 and win64 run the same sessions of the portable C master `platforms/fmi_master.c`
  (built with gcc, and with MinGW-w64 for Wine): Co-Simulation of every FMU, Model Exchange
  where offered, FMU state get/set and serialise/deserialise replays, part of the bad-input
  list. The printed results must agree to 1e-12 (relative, floor 1e-12 absolute; 1e-9 for
  AUVPlant's default start at the surface, see SURFACE_REL_TOL): not bit for
  bit, because the two binaries call different math libraries (glibc's libm on Linux, the
  MinGW CRT and Rust's own on Windows), whose sin/cos/exp may differ in the last bit. Error
  statuses and messages, and the state replays (bit-identical within each binary), must be
  the same on both.
- win64 catches a panic: a test build of Trivial (`panic-probe` feature, built by
  `cargo xtask test` into AUV_FMU_PROBES) panics in doStep on a given input; the call must
  return fmi2Fatal with the panic message logged, and the DLL must stay usable.
- The GUID and the start values do not depend on the platform: the example
  `every_model_description` built for win64 prints, under Wine, exactly the modelDescription.xml
  inside the FMUs (written on Linux).
- win64 and darwin64 structurally: exactly the fmi2* functions exported, only system
  libraries imported; darwin64 one universal Mach-O with x86_64 and arm64 slices, loading only
  libSystem, install name `@rpath/<id>.dylib`, arm64 slice signed (macOS binaries cannot run
  here).
"""

from __future__ import annotations

import glob
import math
import os
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest

from hardening.fmi2c import dist_fmus
from hardening.native import ensure_tool
from platforms import Binaries, build_masters, ensure_wine, run_master, wine_env

PLATFORM_FILES = {"linux64": "so", "win64": "dll", "darwin64": "dylib"}
REL_TOL = 1e-12
# AUVPlant's default start floats at the surface (issue 11): every step then evaluates the
# hull's immersion per station (acos, sqrt of libm), and last-bit differences between glibc and
# the MinGW CRT grow along the session (the float's slow oscillations amplify them): measured
# 1.3e-12 relative after 1 s, 1.9e-11 after 2 s, 1.9e-10 worst over the whole session (16 500
# numbers, 4 562 bit-identical). Sessions away from the surface keep REL_TOL.
SURFACE_REL_TOL = 1e-9
SURFACE_STARTS = {"AUVPlant"}
# What a Rust cdylib for x86_64-pc-windows-gnu may import: Windows' own DLLs (the C runtime
# msvcrt.dll ships with every Windows), no MinGW runtime (libgcc_s_seh, libwinpthread).
WIN64_SYSTEM_DLLS = {"kernel32.dll", "ntdll.dll", "msvcrt.dll", "bcryptprimitives.dll", "advapi32.dll",
                     "ws2_32.dll", "userenv.dll", "api-ms-win-core-synch-l1-2-0.dll",
                     "api-ms-win-core-winrt-error-l1-1-0.dll"}
# libSystem only (in the dyld shared cache of every macOS): the libiconv that Rust's libc crate
# asks for on Apple targets is unused and dropped by the linker (-dead_strip_dylibs).
DARWIN_SYSTEM = {"/usr/lib/libSystem.B.dylib"}
# std defines these two helpers of C code's `@available` as weak symbols whose explicit linkage
# keeps default visibility; only the linker's export list (rustc's -exported_symbols_list, which
# ld64.lld applies) keeps them in. They must not be exported.
STD_WEAK_HELPERS = {"__isOSVersionAtLeast", "__isPlatformVersionAtLeast"}
# Defined by the linker in every Mach-O dylib.
DARWIN_LINKER_SYMBOLS = {"__mh_dylib_header", "___dso_handle"}


def fmus():
    dist = os.environ.get("AUV_FMU_DIST")
    return dist_fmus(Path(dist)) if dist else []


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    return tmp_path_factory.mktemp("platforms")


@pytest.fixture(scope="module")
def masters(work):
    return build_masters(work)


@pytest.fixture(params=fmus(), ids=lambda p: p.stem)
def fmu(request, work):
    return Binaries(request.param, work / request.param.stem)


def test_every_fmu_and_the_ssp_carry_every_platform(dist_dir):
    found = fmus()
    assert found
    archives = [(p.name, zipfile.ZipFile(p)) for p in found]
    with zipfile.ZipFile(dist_dir / "AUVSystem.ssp") as ssp:
        for name in ssp.namelist():
            if name.endswith(".fmu"):
                archives.append((f"AUVSystem.ssp:{name}", zipfile.ZipFile(ssp.open(name))))
    assert len(archives) == len(found) + 2
    for name, zf in archives:
        ident = Path(name.split(":")[-1]).stem
        for platform, ext in PLATFORM_FILES.items():
            entry = f"binaries/{platform}/{ident}.{ext}"
            assert entry in zf.namelist(), (
                f"{name} lacks {entry}: `cargo xtask dist` left {platform} out (its output says why)")


def session(fmu: Binaries, masters, platform, work):
    h, steps = fmu.step
    nx = fmu.info.n_states if fmu.info.me else 0
    args = ["session", str(fmu.lib[platform]), fmu.info.guid, fmu.in_vrs, fmu.out_vrs, str(nx), str(steps),
            repr(h)]
    p = run_master(platform, masters[platform], args, fmu.lib[platform].parent, work / "wineprefix")
    assert p.returncode == 0, f"{platform} {fmu.info.model_identifier}: exit {p.returncode}\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}"
    return p.stdout.splitlines()


def place_shim(masters, fmu: Binaries):
    """Wine 8 lacks bcryptprimitives.dll (real Windows has it): the test-only shim goes beside
    the DLL, which the master loads with LOAD_WITH_ALTERED_SEARCH_PATH."""
    shim = masters["win64"].parent / "bcryptprimitives.dll"
    (fmu.lib["win64"].parent / shim.name).write_bytes(shim.read_bytes())


def test_win64_sessions_equal_linux64(fmu, masters, work):
    place_shim(masters, fmu)
    lin = session(fmu, masters, "linux64", work)
    win = session(fmu, masters, "win64", work)
    assert len(lin) == len(win), (len(lin), len(win))
    assert any(line.startswith("cs ") for line in lin)
    assert (fmu.info.me and fmu.info.n_states > 0) == any(line.startswith("me-x ") for line in lin)
    assert sum(line.startswith("bad ") for line in lin) >= 4
    worst, identical, total = 0.0, 0, 0
    tol = SURFACE_REL_TOL if fmu.info.model_identifier in SURFACE_STARTS else REL_TOL
    for a, b in zip(lin, win):
        ta, tb = a.split(), b.split()
        if ta[0] in ("cs", "me-x", "me-dx"):
            assert ta[:2] == tb[:2] and len(ta) == len(tb), (a, b)
            for x, y in zip(map(float, ta[2:]), map(float, tb[2:])):
                assert math.isfinite(x) and math.isfinite(y), (a, b)
                total += 1
                identical += x == y
                err = abs(x - y) / max(1.0, abs(x))
                worst = max(worst, err)
                assert err <= tol, f"{fmu.info.model_identifier}: linux64 {x!r} vs win64 {y!r}\n{a}\n{b}"
        else:
            # bad-input statuses and messages, state replays: the same on both
            assert a == b
    print(f"{fmu.info.model_identifier}: {total} numbers, {identical} bit-identical, "
          f"worst relative difference {worst:.2e}")


# Load/unload cycles of each win64 DLL under Wine, after 20 warm-up cycles, against the issue's
# bound of 1 KiB retained per cycle, over what the host itself keeps per load (the same cycles
# with no fmi2 call: Wine 8 keeps ~0.4-1 KiB per LoadLibrary / FreeLibrary of any DLL, a plain C
# one too, measured in its page-granular working set). Measured here: a full FMU cycle adds
# nothing over that, for Trivial as for AUVPlant, whose tables alone are tens of KiB per load
# without the unload hook. 500 cycles: under Wine each load of these DLLs takes one TLS index
# that FreeLibrary does not return (Wine's slot for the DLL's static TLS or Rust std's key: not
# found out; real Windows not tried), so a process aborts after ~1090 loads ("out of TLS
# indexes") even with no fmi2 call made.
WIN_LOAD_CYCLES = 500
WIN_LOAD_BOUND_KIB = WIN_LOAD_CYCLES  # 1 KiB per cycle


def win_loads_growth(mode: str, fmu: Binaries, masters, work) -> int:
    h, _ = fmu.step
    args = [mode, str(fmu.lib["win64"]), fmu.info.guid, str(WIN_LOAD_CYCLES), repr(h)]
    p = run_master("win64", masters["win64"], args, fmu.lib["win64"].parent, work / "wineprefix")
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    m = re.search(r"memory_kib_before=(\d+) memory_kib_after=(\d+)", p.stdout)
    assert m, p.stdout
    print(f"{fmu.info.model_identifier} win64 {mode}: working set {m.group(1)} KiB after warm-up, "
          f"{m.group(2)} KiB after {WIN_LOAD_CYCLES} cycles")
    return int(m.group(2)) - int(m.group(1))


def test_win64_load_unload_cycles_keep_memory_flat(fmu, masters, work):
    place_shim(masters, fmu)
    host = win_loads_growth("bare-loads", fmu, masters, work)
    grown = win_loads_growth("loads", fmu, masters, work)
    assert grown - host <= WIN_LOAD_BOUND_KIB, (
        f"grew by {grown} KiB over {WIN_LOAD_CYCLES} load/unload cycles ({host} KiB without fmi2 calls)")


def objdump(*args) -> str:
    tool = llvm_tool("llvm-objdump")
    return subprocess.run([tool, *args], capture_output=True, text=True, check=True).stdout


def test_win64_exports_only_fmi2_and_imports_only_system_dlls(fmu):
    dll = fmu.lib["win64"]
    text = objdump("-p", str(dll))
    imported = {m.lower() for m in re.findall(r"DLL Name: (\S+)", text)}
    assert imported <= WIN64_SYSTEM_DLLS, f"{dll.name} imports {sorted(imported - WIN64_SYSTEM_DLLS)}"
    exports = text.split("Export Table:")[1].split("\n\n")[0] if "Export Table:" in text else ""
    names = re.findall(r"^\s+\d+\s+0x[0-9a-f]+\s+(\S+)$", exports, re.M)
    assert names and all(n.startswith("fmi2") for n in names), names
    assert set(names) == fmi2_exports_of_linux64(fmu)


def llvm_tool(name: str) -> str:
    """An LLVM tool: Debian's `llvm` links some into /usr/bin, the rest (llvm-lipo) stay in
    /usr/lib/llvm-N/bin."""
    ensure_tool("llvm-objdump", "llvm")
    found = shutil.which(name) or next(iter(sorted(glob.glob(f"/usr/lib/llvm-*/bin/{name}"))), None)
    assert found, f"{name} not found (Debian package llvm)"
    return found


def fmi2_exports_of_linux64(fmu: Binaries) -> set[str]:
    linux = subprocess.run([ensure_tool("nm", "binutils"), "-D", "--defined-only", str(fmu.lib["linux64"])],
                           capture_output=True, text=True, check=True).stdout.split()
    return {s for s in linux if s.startswith("fmi2")}


def darwin_exports(dylib: Path, arch: str) -> set[str]:
    out = subprocess.run([llvm_tool("llvm-nm"), "--arch", arch, "-gU", "-j", str(dylib)], capture_output=True,
                         text=True, check=True).stdout.split()
    return {s.removeprefix("_") for s in out if s not in DARWIN_LINKER_SYMBOLS}


def darwin_load_commands(dylib: Path, arch: str) -> list[dict[str, str]]:
    """The load commands of one slice, each as its `key value` lines."""
    text = objdump("--macho", f"--arch={arch}", "--private-headers", str(dylib))
    commands = []
    for block in re.split(r"^Load command \d+\n", text, flags=re.M)[1:]:
        fields = {}
        for line in block.splitlines():
            key, _, value = line.strip().partition(" ")
            fields.setdefault(key, value.strip())
        commands.append(fields)
    return commands


def test_darwin64_is_universal_and_links_only_libsystem(fmu):
    dylib = fmu.lib["darwin64"]
    archs = subprocess.run([llvm_tool("llvm-lipo"), "-archs", str(dylib)], capture_output=True, text=True,
                           check=True).stdout.split()
    assert sorted(archs) == ["arm64", "x86_64"], archs
    for arch in archs:
        header = objdump("--macho", f"--arch={arch}", "--private-header", str(dylib))
        assert "DYLIB" in header, header
        commands = darwin_load_commands(dylib, arch)
        loaded = [c["name"].split(" (offset")[0] for c in commands if c["cmd"] == "LC_LOAD_DYLIB"]
        assert loaded == sorted(DARWIN_SYSTEM), (arch, loaded)
        # No weak, re-exported or lazily loaded libraries either.
        others = [c["cmd"] for c in commands if "DYLIB" in c["cmd"] and c["cmd"] not in ("LC_LOAD_DYLIB", "LC_ID_DYLIB")]
        assert not others, (arch, others)
        assert fmi2_exports_of_linux64(fmu) <= darwin_exports(dylib, arch), arch


def test_darwin64_install_name_is_rpath_and_its_file_name(fmu):
    """LC_ID_DYLIB: `@rpath/<id>.dylib` (as CMake writes it, so the Reference-FMUs), not the build
    machine's path."""
    dylib = fmu.lib["darwin64"]
    for arch in ("x86_64", "arm64"):
        ids = [c["name"].split(" (offset")[0] for c in darwin_load_commands(dylib, arch) if c["cmd"] == "LC_ID_DYLIB"]
        assert ids == [f"@rpath/{fmu.info.model_identifier}.dylib"], (arch, ids)
        # llvm-objdump's own reading of it agrees
        lines = objdump("--macho", f"--arch={arch}", "--dylib-id", str(dylib)).splitlines()
        assert lines[-1].strip() == ids[0], (arch, lines)


def test_darwin64_arm64_slice_is_signed(fmu):
    """Apple silicon refuses to map code without a signature; the linker signs the arm64 slice ad hoc, and
    nothing may change the slice after the link (the signature covers its bytes)."""
    commands = darwin_load_commands(fmu.lib["darwin64"], "arm64")
    assert any(c["cmd"] == "LC_CODE_SIGNATURE" for c in commands)


def darwin_export_trie(dylib: Path, arch: str) -> dict[str, str]:
    """The export trie (what dyld looks symbols up in): name without the leading `_` -> flags."""
    trie = objdump("--macho", f"--arch={arch}", "--exports-trie", str(dylib))
    entries = {}
    for line in trie.splitlines():
        if line.startswith("0x"):
            _, name, *flags = line.split(maxsplit=2)
            entries[name.removeprefix("_")] = " ".join(flags)
    return {k: v for k, v in entries.items() if "_" + k not in DARWIN_LINKER_SYMBOLS}


def test_darwin64_exports_only_fmi2(fmu):
    """The symbol table's external definitions and the export trie (what dyld looks symbols up
    in) hold exactly the fmi2* functions of the linux64 binary on both slices: no Rust symbol,
    none of std's weak availability helpers."""
    dylib = fmu.lib["darwin64"]
    fmi2 = fmi2_exports_of_linux64(fmu)
    for arch in ("x86_64", "arm64"):
        assert darwin_exports(dylib, arch) == fmi2, arch
        assert set(darwin_export_trie(dylib, arch)) == fmi2, arch
        assert not STD_WEAK_HELPERS & darwin_exports(dylib, arch), arch


def test_darwin64_slices_carry_unwind_tables(fmu):
    """The FMI layer catches panics with catch_unwind, which on macOS needs the compact unwind
    table (`__TEXT,__unwind_info`) in each slice; the link must not drop it."""
    dylib = fmu.lib["darwin64"]
    for arch in ("x86_64", "arm64"):
        sections = objdump("--macho", f"--arch={arch}", "--section-headers", str(dylib))
        assert "__unwind_info" in sections, (arch, sections)


def probes() -> Path:
    value = os.environ.get("AUV_FMU_PROBES")
    if not value:
        pytest.fail("AUV_FMU_PROBES is not set: `cargo xtask test` builds the test-only binaries there")
    return Path(value)


def test_win64_catches_a_panic(masters, work):
    dll = probes() / "win64" / "Trivial.dll"
    assert dll.is_file(), dll
    guid = (probes() / "win64" / "Trivial.guid").read_text().strip()
    shim = masters["win64"].parent / "bcryptprimitives.dll"
    (dll.parent / shim.name).write_bytes(shim.read_bytes())
    p = run_master("win64", masters["win64"], ["panic", str(dll), guid, "0", "-12345"], dll.parent,
                   work / "wineprefix")
    assert p.returncode == 0, p.stdout + p.stderr
    assert "panic status=4 logged=1 message=fmi2DoStep: panic in the model: panic probe" in p.stdout, p.stdout
    assert "panic then-usable step=ok" in p.stdout


def test_model_descriptions_are_the_same_on_win64(dist_dir, work):
    """Run on Windows, the table code gives the very modelDescription.xml written on Linux."""
    exe = probes() / "win64" / "every_model_description.exe"
    p = subprocess.run([ensure_wine(), str(exe)], capture_output=True, text=True,
                       env=wine_env(work / "wineprefix"), timeout=600)
    assert p.returncode == 0, p.stderr
    blocks = re.split(r"^==== (\S+) (\S+)\n", p.stdout.replace("\r\n", "\n"), flags=re.M)[1:]
    assert len(blocks) == 3 * 4
    for ident, guid, xml in zip(blocks[0::3], blocks[1::3], blocks[2::3]):
        with zipfile.ZipFile(dist_dir / f"{ident}.fmu") as zf:
            shipped = zf.read("modelDescription.xml").decode()
        assert f'guid="{guid}"' in shipped, (ident, guid)
        # The build's date (the commit's time, written by the packager) is the one attribute
        # the table code does not produce; everything computed from floats must match.
        undated, dates = re.subn(r' generationDateAndTime="[^"]*"', "", shipped, count=1)
        assert dates == 1, f"{ident}: the shipped modelDescription.xml has no generationDateAndTime"
        assert xml == undated, f"{ident}: modelDescription.xml computed on win64 differs from the shipped one"

