"""Builds and runs hardening/fmu_driver.c (a C master: memcheck session, RSS cycles, threads)."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

from hardening.fmi2c import read_model_info

SOURCE = Path(__file__).with_name("fmu_driver.c")


def ensure_tool(name: str, package: str) -> str:
    """The path of `name`; installs Debian's `package` if it is missing (we are root)."""
    path = shutil.which(name)
    if path is None:
        print(f"{name} not found: apt-get install -y {package}")
        subprocess.run(["apt-get", "update", "-q"], check=False)
        subprocess.run(["apt-get", "install", "-y", "-q", package], check=True)
        path = shutil.which(name)
    assert path, f"{name} is not available even after apt-get install {package}"
    return path


def build_driver(out_dir: Path) -> Path:
    exe = out_dir / "fmu_driver"
    gcc = ensure_tool("gcc", "gcc")
    subprocess.run([gcc, "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-o", str(exe), str(SOURCE),
                    "-ldl", "-lpthread", "-lm"], check=True)
    return exe


class Unpacked:
    """An FMU unzipped into `dir`, with what the driver needs to know about it."""

    def __init__(self, fmu: Path, dir: Path):
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(dir)
            self.info = read_model_info(zf.read("modelDescription.xml"))
        self.so = dir / "binaries" / "linux64" / f"{self.info.model_identifier}.so"
        # The driver perturbs inputs around 0 (by up to 0.01): inputs whose range excludes that
        # (the autopilot's u_ref >= 0.1 m/s) keep their start values.
        ins = [v.vr for v in self.info.of("Real", "input")
               if (v.min is None or v.min <= 0.0) and (v.max is None or v.max >= 0.011)]
        outs = [v.vr for v in self.info.of("Real", "output")]
        self.in_vrs = ",".join(map(str, ins)) or "-"
        self.out_vrs = ",".join(map(str, outs)) or "-"

    def args(self, mode: str, n: int) -> list[str]:
        return [mode, str(self.so), self.info.guid, self.in_vrs, self.out_vrs, str(n)]
