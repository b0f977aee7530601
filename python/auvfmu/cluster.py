"""Dask clusters for campaigns: a LocalCluster, or a running scheduler checked before use.

An external cluster is checked before any run, with messages that say what to do:
- the scheduler must answer within a few seconds (a plain TCP connect first, so a wrong address
  is reported at once instead of as an OSError after Dask's 30 s timeout);
- every worker must import the runner: workers that lack `auvfmu` get it shipped
  (Client.upload_file of a zip of this package); a worker that still cannot import it (no fmpy,
  another Python) is named with its ImportError;
- every worker must be able to read the FMU at the spec's path.
"""

from __future__ import annotations

import logging
import os
import socket
import tempfile
import zipfile
from pathlib import Path
from urllib.parse import urlparse


class ClusterError(RuntimeError):
    pass


PACKAGE = Path(__file__).resolve().parent


def local_cluster(workers: int | None = None):
    """A LocalCluster of single-threaded worker processes (default: one per core) and its client."""
    import dask
    from dask.distributed import Client, LocalCluster

    n = workers or os.cpu_count() or 1
    # Dask's statistical profiler samples every worker's stack 100 times a second, which costs a
    # run-bound worker CPU time and keeps profiles in memory; a campaign has no use for it.
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.ERROR)
    return cluster, Client(cluster)


def _reachable(address: str, timeout: float) -> None:
    u = urlparse(address if "://" in address else f"tcp://{address}")
    if u.scheme not in ("tcp", "tls") or not u.hostname:
        raise ClusterError(f"--scheduler {address}: expected an address such as tcp://HOST:8786")
    port = u.port or 8786
    try:
        with socket.create_connection((u.hostname, port), timeout=timeout):
            pass
    except OSError as e:
        raise ClusterError(f"cannot reach the Dask scheduler at {address} ({u.hostname}:{port}): "
                           f"{e.strerror or e}. Is `dask scheduler` running there, and is the address "
                           "right?") from None


def connect(address: str, timeout: float = 5.0):
    from dask.distributed import Client

    _reachable(address, timeout)
    try:
        return Client(address, timeout=f"{max(timeout, 5.0)}s")
    except (OSError, TimeoutError) as e:
        raise ClusterError(f"the Dask scheduler at {address} accepted a connection but did not answer as "
                           f"a scheduler: {e}") from None


# The probe runs on each worker. It is compiled here from source in a namespace of its own, so
# cloudpickle ships it by value: it runs on workers that cannot import auvfmu at all.
_PROBE_SRC = '''
def probe(fmu):
    import os, sys
    out = {"python": sys.version.split()[0], "error": "", "fmu": os.path.isfile(fmu)}
    try:
        import auvfmu.runner
        out["auvfmu"] = os.path.dirname(auvfmu.runner.__file__)
    except Exception as e:
        out["error"] = type(e).__name__ + ": " + str(e)
        out["missing"] = getattr(e, "name", None)
    return out
'''


def _probe_fn():
    ns = {"__name__": "auvfmu_probe_by_value"}
    exec(compile(_PROBE_SRC, "<auvfmu probe>", "exec"), ns)
    return ns["probe"]


def _package_zip(folder: str) -> Path:
    path = Path(folder) / "auvfmu.zip"
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(PACKAGE.glob("*.py")):
            z.write(f, f"auvfmu/{f.name}")
    return path


def prepare_workers(client, fmu: str, wait: float = 10.0) -> int:
    """Checks (and if needed ships the runner to) every worker; returns the number of workers."""
    try:
        client.wait_for_workers(1, timeout=wait)
    except (TimeoutError, OSError):
        raise ClusterError(f"the Dask scheduler has no workers (waited {wait:.0f} s): start some with "
                           "`dask worker tcp://HOST:8786`") from None
    probe = _probe_fn()
    res = client.run(probe, fmu)
    if any(r["error"] and r.get("missing") == "auvfmu" for r in res.values()):
        with tempfile.TemporaryDirectory(prefix="auvfmu-upload-") as d:
            client.upload_file(str(_package_zip(d)), load=True)
        res = client.run(probe, fmu)
    bad = {w: r for w, r in res.items() if r["error"]}
    if bad:
        lines = "; ".join(f"{w}: {r['error']}" for w, r in sorted(bad.items()))
        raise ClusterError(f"{len(bad)} of {len(res)} Dask workers cannot import the campaign runner "
                           f"(auvfmu.runner needs fmpy and numpy in the worker's Python): {lines}")
    blind = sorted(w for w, r in res.items() if not r["fmu"])
    if blind:
        raise ClusterError(f"{len(blind)} of {len(res)} Dask workers cannot read the FMU at {fmu}: "
                           f"{', '.join(blind)} (workers must see the FMU at the same path, e.g. a shared "
                           "folder)")
    return len(res)
