"""A campaign's output directory, written as the runs finish so that nothing done is lost.

    out/campaign.json         the campaign's fingerprint (auvfmu.spec.Campaign.fingerprint) and size
    out/parts/part-*.parquet  the rows of finished runs, one file per finished batch, each written
                              to a temporary name and renamed (a part is whole or absent)
    out/results.parquet/.csv  all rows in run order, rewritten at the end (and on Ctrl-C)

`--resume` reads the parts, checks the fingerprint (same FMU, seed, design, distributions,
scenario, controllers; `runs` may grow unless the design is lhs) and runs only the missing ids
(and those lost with a crashed worker).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pandas as pd


class StoreError(RuntimeError):
    pass


class Store:
    def __init__(self, out: Path):
        self.out = Path(out)
        self.parts = self.out / "parts"
        self.meta = self.out / "campaign.json"

    def has_results(self) -> bool:
        return self.meta.exists() or (self.parts.is_dir() and any(self.parts.glob("part-*.parquet")))

    def start(self, fingerprint: str, runs: int, spec: str, resume: bool, overwrite: bool) -> None:
        if self.has_results() and not (resume or overwrite):
            raise StoreError(f"{self.out} holds results of a campaign: continue it with --resume, "
                             "replace it with --overwrite, or choose another --out")
        if self.has_results() and resume:
            try:
                meta = json.loads(self.meta.read_text())
            except (OSError, ValueError) as e:
                raise StoreError(f"{self.meta}: cannot be read ({e}); cannot resume") from None
            if meta.get("fingerprint") != fingerprint:
                raise StoreError(f"{self.out} holds a different campaign (spec, FMU or design changed "
                                 "since it ran; only `runs` may grow): use another --out or --overwrite")
        if overwrite and not resume:
            for p in self.parts.glob("part-*.parquet") if self.parts.is_dir() else []:
                p.unlink()
            for name in ("results.parquet", "results.csv", "summary.csv"):
                (self.out / name).unlink(missing_ok=True)
        self.parts.mkdir(parents=True, exist_ok=True)
        tmp = self.meta.with_suffix(".json.tmp")
        tmp.write_text(json.dumps({"fingerprint": fingerprint, "runs": runs, "spec": spec}, indent=1))
        os.replace(tmp, self.meta)

    def discard_if_empty(self) -> None:
        if self.parts.is_dir() and not any(self.parts.iterdir()):
            self.parts.rmdir()
            self.meta.unlink(missing_ok=True)
            if not any(self.out.iterdir()):
                self.out.rmdir()

    def write_part(self, rows: list[dict], columns: list[str]) -> None:
        if not rows:
            return
        df = pd.DataFrame(rows, columns=columns)
        first = int(df["run_id"].min())
        path = self.parts / f"part-{first:08d}-{len(df):05d}-{time.time_ns()}.parquet"
        tmp = path.with_suffix(".tmp")
        df.to_parquet(tmp, engine="pyarrow", index=False)
        os.replace(tmp, path)

    def read(self) -> pd.DataFrame | None:
        # Oldest first, so a run re-run on --resume (lost with a worker) overrides its old row.
        files = sorted(self.parts.glob("part-*.parquet"), key=lambda p: (p.stat().st_mtime_ns, p.name)) \
            if self.parts.is_dir() else []
        if not files:
            return None
        df = pd.concat([pd.read_parquet(f) for f in files], ignore_index=True)
        return df.drop_duplicates("run_id", keep="last").sort_values("run_id").reset_index(drop=True)

    def done_ids(self) -> set[int]:
        """Runs that need not run again: all but those lost with a worker (re-run on --resume)."""
        df = self.read()
        if df is None:
            return set()
        lost = df["message"].astype(str).str.startswith("task lost")
        return set(int(i) for i in df.loc[~lost, "run_id"])
