"""Running the FMUs' binaries of other platforms: the portable C master fmi_master.c built for
linux64 (gcc) and win64 (MinGW-w64, run under Wine), and the tools that inspect binaries that
cannot run here (darwin64)."""

from __future__ import annotations

import os
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from hardening.fmi2c import read_model_info
from hardening.native import ensure_tool

HERE = Path(__file__).parent
MASTER = HERE / "fmi_master.c"
PRNG_SHIM = HERE / "prng_shim.c"
WINE = "/usr/lib/wine/wine64"  # Debian's wine64 installs no `wine` on PATH


def ensure_wine() -> str:
    if not Path(WINE).exists():
        subprocess.run(["apt-get", "update", "-q"], check=False)
        subprocess.run(["apt-get", "install", "-y", "-q", "--no-install-recommends", "wine64"], check=True)
    assert Path(WINE).exists(), f"{WINE} missing after apt-get install wine64"
    return WINE


def build_masters(out: Path) -> dict[str, Path]:
    """The master for linux64 and win64 (plus the test-only bcryptprimitives shim for Wine)."""
    flags = ["-O1", "-Wall", "-Wextra", "-Werror"]
    gcc = ensure_tool("gcc", "gcc")
    linux = out / "fmi_master"
    subprocess.run([gcc, *flags, "-o", str(linux), str(MASTER), "-ldl", "-lm"], check=True)
    mingw = ensure_tool("x86_64-w64-mingw32-gcc", "gcc-mingw-w64-x86-64")
    win = out / "fmi_master.exe"
    # -static: no MinGW runtime DLL beside the master either.
    subprocess.run([mingw, *flags, "-static", "-o", str(win), str(MASTER), "-lpsapi"], check=True)
    subprocess.run([mingw, *flags, "-shared", "-o", str(out / "bcryptprimitives.dll"), str(PRNG_SHIM),
                    "-ladvapi32"], check=True)
    return {"linux64": linux, "win64": win}


def wine_env(prefix: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.update(WINEPREFIX=str(prefix), WINEDEBUG="-all", WINEDLLOVERRIDES="mscoree,mshtml=")
    return env


class Binaries:
    """One FMU's modelDescription and its binaries, unzipped into `dir`."""

    def __init__(self, fmu: Path, dir: Path):
        with zipfile.ZipFile(fmu) as zf:
            self.names = zf.namelist()
            zf.extractall(dir)
            xml = zf.read("modelDescription.xml")
        self.info = read_model_info(xml)
        # The master runs the default experiment's communication step, for at most 300 steps.
        de = ET.fromstring(xml).find("DefaultExperiment")
        h = float(de.get("stepSize", "0.01"))
        n = round((float(de.get("stopTime", "1")) - float(de.get("startTime", "0"))) / h)
        self.step = (h, max(10, min(n, 300)))
        ident = self.info.model_identifier
        self.lib = {
            "linux64": dir / "binaries" / "linux64" / f"{ident}.so",
            "win64": dir / "binaries" / "win64" / f"{ident}.dll",
            "darwin64": dir / "binaries" / "darwin64" / f"{ident}.dylib",
        }
        # The master perturbs inputs around 0 (by up to 4/512): inputs whose range excludes
        # that keep their start values.
        ins = [v.vr for v in self.info.of("Real", "input")
               if (v.min is None or v.min <= -0.01) and (v.max is None or v.max >= 0.01)]
        outs = [v.vr for v in self.info.of("Real", "output")]
        self.in_vrs = ",".join(map(str, ins)) or "-"
        self.out_vrs = ",".join(map(str, outs)) or "-"


def run_master(platform: str, master: Path, args: list[str], cwd: Path, wineprefix: Path,
               timeout: float = 600) -> subprocess.CompletedProcess:
    if platform == "win64":
        cmd, env = [ensure_wine(), str(master), *args], wine_env(wineprefix)
    else:
        cmd, env = [str(master), *args], None
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=env, timeout=timeout)
