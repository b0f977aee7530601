"""Campaign specs: reading, checking against the FMU's modelDescription, drawing the samples.

A spec is a TOML file (see campaigns/*.toml and README "Campaigns"). Every check happens here,
before any run, and a failure is a :class:`SpecError` naming the offending field, e.g.
``parameters.X_uu.low: 3 > high = 2`` or ``parameters.x_g.unit: 'deg' (rad) is not a unit of
x_g, which is in 'm' (m)``:
- a value with a `unit` is converted into the FMU variable's unit (from its modelDescription);
  a unit of another dimension is an error;
- every sample must lie within the variable's min/max: a uniform range beyond them is an error,
  a normal distribution is refused unless it says `truncate = true` (then it is truncated to
  min/max, and to low/high when it gives them);
- derived quantities (buoyancy_excess_g -> B) take m and g from the run's own values: sampled,
  else the scenario's, else the FMU's defaults.

Samples: run i's point u in [0, 1)^d comes from the design (auvfmu.sampling: random, sobol, lhs,
saltelli) and each parameter's inverse CDF maps it to a value, so a run's sample depends only on
the seed and i (lhs: and runs), never on how many workers ran the campaign.
"""

from __future__ import annotations

import re
import difflib
import hashlib
import json
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import sampling, units

# Derived parameters: a name the spec may sample that is not an FMU variable, and the FMU
# parameter it sets. buoyancy_excess_g is B - W in grams: B = m g + g * grams / 1000.
DERIVED = {
    "buoyancy_excess_g": "B",
}

# The runs' metrics and their units (criteria may be given in any unit of the same dimension).
METRIC_UNITS = {"cross_track_rmse": "m", "max_depth_error": "m", "time_to_complete": "s", "energy": "J"}

TOP_KEYS = {"fmu", "dist", "runs", "seed", "controllers", "controller_parameter", "scenario",
            "parameters", "inject_failure_at", "output", "workers", "sampling", "criteria",
            "sensitivity", "report"}
DIST_KEYS = {"dist", "low", "high", "mean", "std", "percent", "unit", "truncate"}
SCENARIO_KEYS = {"name", "stop_time", "step"}
CRITERION_KEYS = {"max", "min", "unit"}
SENSITIVITY_METHODS = ("sobol",)  # SALib Sobol' on a Saltelli design

ROOT = Path(__file__).resolve().parents[2]


class SpecError(ValueError):
    """A spec that cannot run; the message starts with the field's name."""


@dataclass(frozen=True)
class Distribution:
    """A parameter's distribution in the FMU's unit (already converted from the spec's).

    `lo`/`hi`: truncation bounds of a normal (may be infinite); `unit`: the spec's unit (what
    the report shows), `to_spec`: FMU value -> spec unit."""
    name: str
    kind: str  # "uniform" or "normal"
    a: float  # uniform: low; normal: mean
    b: float  # uniform: high; normal: std
    lo: float = -math.inf
    hi: float = math.inf
    unit: str = ""
    fmu_unit: str = ""
    spec_factor: float = 1.0  # spec value = FMU value * spec_factor (+ no offsets for our units)
    limits: tuple = (-math.inf, math.inf)  # the FMU variable's min/max

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Inverse CDF: the values of the points u in [0, 1)."""
        if self.kind == "uniform":
            return self.a + u * (self.b - self.a)
        from scipy.stats import norm
        if self.b == 0.0:
            return np.full_like(u, self.a)
        u = np.clip(u, 1e-12, 1 - 1e-12)  # a Sobol' point can be exactly 0
        if math.isinf(self.lo) and math.isinf(self.hi):
            return self.a + self.b * norm.ppf(u)
        cl, ch = norm.cdf((self.lo - self.a) / self.b), norm.cdf((self.hi - self.a) / self.b)
        return np.clip(self.a + self.b * norm.ppf(cl + u * (ch - cl)), self.lo, self.hi)

    def bounds(self) -> tuple[float, float]:
        """Smallest and largest value a sample can take."""
        if self.kind == "uniform":
            return self.a, self.b
        if self.b == 0.0:
            return self.a, self.a
        return self.lo, self.hi

    def describe(self) -> str:
        f, u = self.spec_factor, self.unit
        if self.kind == "uniform":
            return f"uniform [{self.a * f:.6g}, {self.b * f:.6g}] {u}".rstrip()
        t = ""
        if not (math.isinf(self.lo) and math.isinf(self.hi)):
            t = f", truncated to [{self.lo * f:.6g}, {self.hi * f:.6g}]"
        return f"normal mean {self.a * f:.6g} std {self.b * f:.6g}{t} {u}".rstrip()


@dataclass(frozen=True)
class Criterion:
    """A pass/fail criterion on a metric, bounds in the metric's SI unit."""
    metric: str
    max: float | None
    min: float | None
    unit: str  # the spec's unit (messages and report)
    factor: float  # spec value = SI value / factor

    def check(self, v: float) -> str:
        """'' when the value passes, else why it fails."""
        f = self.factor
        if v is None or not math.isfinite(v):
            return f"{self.metric} not available"
        if self.max is not None and v > self.max:
            return f"{self.metric} {v / f:.4g} {self.unit} > {self.max / f:.4g} {self.unit}"
        if self.min is not None and v < self.min:
            return f"{self.metric} {v / f:.4g} {self.unit} < {self.min / f:.4g} {self.unit}"
        return ""

    def describe(self) -> str:
        f = self.factor
        parts = []
        if self.min is not None:
            parts.append(f">= {self.min / f:.6g} {self.unit}")
        if self.max is not None:
            parts.append(f"<= {self.max / f:.6g} {self.unit}")
        return f"{self.metric} " + " and ".join(parts)


@dataclass
class Campaign:
    """A checked spec."""
    fmu: Path
    runs: int  # samples (saltelli: base points x (d + 2))
    seed: int
    scenario_name: str
    stop_time: float
    step: float
    scenario_values: dict  # FMU parameter -> value, every run
    controllers: dict  # controller label -> {FMU variable: value}
    distributions: list  # [Distribution], spec order
    inject_failure_at: list
    output: Path | None
    workers: int | None
    mode: str  # "mission" (the FMU has mission outputs) or "plant" (metrics from the plant's outputs)
    defaults: dict = field(default_factory=dict)  # FMU parameter -> start value (Real)
    spec_path: Path | None = None
    sampling: str = "random"
    criteria: list = field(default_factory=list)  # [Criterion]
    require_complete: bool = False  # a run that does not complete the mission fails
    sensitivity: str | None = None  # "sobol" (SALib), else rank correlations only
    base_samples: int | None = None  # saltelli: base points N (runs = N (d + 2))
    worst_runs: int = 3  # trajectories re-run, saved and plotted in the report
    derived_from: dict = field(default_factory=dict)  # m, g: where a derived value takes them

    @property
    def sampled_names(self) -> list[str]:
        return [d.name for d in self.distributions]

    def samples(self, lo: int = 0, hi: int | None = None) -> list[dict]:
        """Samples lo..hi-1: [{parameter: value}] in the FMU's units, derived ones included."""
        hi = self.runs if hi is None else hi
        u = sampling.points(self.sampling, len(self.distributions), self.seed, self.runs, lo, hi)
        columns = {d.name: d.ppf(u[:, k]) for k, d in enumerate(self.distributions)}
        out = []
        for r in range(hi - lo):
            s = {name: float(col[r]) for name, col in columns.items()}
            if "buoyancy_excess_g" in s:
                m = s.get("m", self.scenario_values.get("m", self.defaults.get("m")))
                g = s.get("g", self.scenario_values.get("g", self.defaults.get("g")))
                s["B"] = m * g + g * s["buoyancy_excess_g"] / 1000.0
            out.append(s)
        return out

    def fingerprint(self) -> str:
        """A hash of everything that decides a run's row except the number of runs (designs that
        extend) -- what --resume compares."""
        d = {
            "fmu": str(self.fmu), "fmu_sha256": hashlib.sha256(self.fmu.read_bytes()).hexdigest(), "seed": self.seed,
            "sampling": self.sampling, "stop_time": self.stop_time, "step": self.step,
            "scenario": self.scenario_values, "controllers": self.controllers,
            "distributions": [repr(x) for x in self.distributions], "mode": self.mode,
            "inject": self.inject_failure_at,
        }
        if self.sampling == "lhs":
            d["runs"] = self.runs  # an LHS point depends on runs
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=str).encode()).hexdigest()[:16]

    def table(self) -> str:
        """The resolved campaign, as --check prints it."""
        n_ctrl = len(self.controllers)
        lines = [
            f"FMU        {self.fmu} ({self.mode})",
            f"scenario   {self.scenario_name}: stop_time {self.stop_time:g} s, step {self.step:g} s"
            + "".join(f", {k} = {v}" for k, v in self.scenario_values.items()),
            f"runs       {self.runs} samples x {n_ctrl} controller(s) = {self.runs * n_ctrl} runs, "
            f"seed {self.seed}, design {self.sampling}"
            + (f" ({self.base_samples} base points x {len(self.distributions) + 2})"
               if self.sampling == "saltelli" else ""),
            "controllers " + ", ".join(f"{k} ({', '.join(f'{a} = {b}' for a, b in v.items()) or 'FMU defaults'})"
                                       for k, v in self.controllers.items()),
            "parameters (spec unit -> FMU unit):",
        ]
        w = max([len(d.name) for d in self.distributions] + [9])
        lines.append(f"  {'name':<{w}}  {'distribution (spec unit)':<52} {'samples in (FMU unit)':<26} "
                     f"{'FMU min/max':<22} FMU unit")
        for d in self.distributions:
            lo, hi = d.bounds()
            if d.name in DERIVED:
                target = "sets B (N) from m, g: " + ", ".join(f"{k} {v}" for k, v in self.derived_from.items())
                lim = ""
            else:
                target, lim = d.fmu_unit, f"[{d.limits[0]:.4g}, {d.limits[1]:.4g}]"
            lines.append(f"  {d.name:<{w}}  {d.describe():<52} {f'[{lo:.6g}, {hi:.6g}]':<26} {lim:<22} {target}")
        lines.append("criteria   " + ("; ".join([c.describe() for c in self.criteria]
                                                  + (["mission complete"] if self.require_complete else []))
                                        or "none (every run that does not error passes)"))
        lines.append("sensitivity rank correlations (Spearman)"
                     + (f" and {self.sensitivity} indices (SALib)" if self.sensitivity else ""))
        return "\n".join(lines)


def _num(where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SpecError(f"{where}: must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise SpecError(f"{where}: must be finite, got {value!r}")
    return v


def _unknown(where: str, name: str, known) -> SpecError:
    close = difflib.get_close_matches(name, list(known), n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    return SpecError(f"{where}: unknown name {name!r}{hint}")


def resolve_fmu(name: str, dist: str | None, base: Path) -> Path:
    """An FMU by model name in the dist directory, or by path."""
    if name.endswith(".fmu") or "/" in name:
        p = Path(name)
        return p if p.is_absolute() else (base / p)
    d = Path(dist) if dist else Path(os.environ.get("AUV_FMU_DIST", ROOT / "dist"))
    if not d.is_absolute():
        d = base / d
    return d / f"{name}.fmu"


def _limits(var) -> tuple[float, float]:
    lo = float(var.min) if var is not None and var.min is not None else -math.inf
    hi = float(var.max) if var is not None and var.max is not None else math.inf
    return lo, hi


def _distribution(name: str, table, default: float | None, var=None, md=None,
                  limits: tuple | None = None) -> Distribution:
    """A parameter's distribution converted into the FMU's unit and checked against its min/max
    (`limits`, else the variable's)."""
    where = f"parameters.{name}"
    if not isinstance(table, dict):
        raise SpecError(f"{where}: must be a table such as {{ dist = \"uniform\", low = 1, high = 2 }}")
    for k in table:
        if k not in DIST_KEYS:
            raise _unknown(f"{where}.{k}", k, DIST_KEYS)
    kind = table.get("dist", "uniform")
    if kind not in ("uniform", "normal"):
        raise SpecError(f"{where}.dist: must be \"uniform\" or \"normal\", got {kind!r}")
    unit = table.get("unit")
    if unit is not None and not isinstance(unit, str):
        raise SpecError(f"{where}.unit: must be a unit name such as \"mm\", got {unit!r}")
    truncate = table.get("truncate", False)
    if not isinstance(truncate, bool):
        raise SpecError(f"{where}.truncate: must be true or false, got {truncate!r}")
    if name == "buoyancy_excess_g":
        if unit not in (None, "g"):
            raise SpecError(f"{where}.unit: buoyancy_excess_g is in grams, got {unit!r}")
        conv, sc, shown, fmu_unit = (lambda v: v), 1.0, "g", "g"
    else:
        target = units.fmu_unit(md, var) if var is not None else None
        fmu_unit = target.name if target is not None else ""
        try:
            u, conv = units.converter(unit, target, f"{where}.unit", name)
        except units.UnitError as e:
            raise SpecError(f"{where}.unit: {e}") from None
        sc = units.scale(unit, target)
        shown = unit or fmu_unit
    lo_lim, hi_lim = limits if limits is not None else _limits(var)

    def made(kind, a, b, lo=-math.inf, hi=math.inf):
        return Distribution(name, kind, a, b, lo, hi, unit=shown, fmu_unit=fmu_unit,
                            spec_factor=1.0 / sc if sc else 1.0, limits=(lo_lim, hi_lim))

    if "percent" in table:
        pct = _num(f"{where}.percent", table["percent"])
        if pct < 0:
            raise SpecError(f"{where}.percent: must be >= 0, got {pct}")
        if unit is not None:
            raise SpecError(f"{where}.unit: not used with percent (percent is of the FMU default)")
        if default is None:
            raise SpecError(f"{where}.percent: {name} has no default to take a percent of")
        if default == 0.0:
            raise SpecError(f"{where}.percent: the default of {name} is 0, so +-{pct} % is no range; "
                            "give low/high or mean/std instead")
        if kind == "uniform":
            if "low" in table or "high" in table:
                raise SpecError(f"{where}: give either percent or low/high, not both")
            span = abs(default) * pct / 100.0
            d = made("uniform", default - span, default + span)
        else:
            if "std" in table:
                raise SpecError(f"{where}: give either percent or std, not both")
            mean = conv(_num(f"{where}.mean", table["mean"])) if "mean" in table else default
            d = made("normal", mean, abs(default) * pct / 100.0)
    elif kind == "uniform":
        for k in ("mean", "std"):
            if k in table:
                raise SpecError(f"{where}.{k}: not used by a uniform distribution (low, high or percent)")
        for k in ("low", "high"):
            if k not in table:
                raise SpecError(f"{where}.{k}: missing (a uniform distribution needs low and high, or percent)")
        low = _num(f"{where}.low", table["low"])
        high = _num(f"{where}.high", table["high"])
        if low > high:
            raise SpecError(f"{where}.low: {low} > high = {high}")
        d = made("uniform", conv(low), conv(high))
    else:
        if "std" not in table:
            raise SpecError(f"{where}.std: missing (a normal distribution needs std, or percent)")
        std = _num(f"{where}.std", table["std"])
        if std < 0:
            raise SpecError(f"{where}.std: must be >= 0, got {std}")
        if "mean" in table:
            mean = conv(_num(f"{where}.mean", table["mean"]))
        elif default is not None:
            mean = default
        else:
            raise SpecError(f"{where}.mean: missing ({name} has no default)")
        d = made("normal", mean, std * sc)

    if d.kind == "uniform":
        if truncate:
            raise SpecError(f"{where}.truncate: only for a normal distribution (give a uniform range "
                            "within the FMU's limits)")
        for k, v, ok, lim in (("low", d.a, d.a >= lo_lim, lo_lim), ("high", d.b, d.b <= hi_lim, hi_lim)):
            if not ok:
                key = k if "percent" not in table else "percent"
                raise SpecError(f"{where}.{key}: {k} = {v * d.spec_factor:.6g} {d.unit} is outside the "
                                f"FMU's range of {name} [{lo_lim:.6g}, {hi_lim:.6g}] {fmu_unit}".rstrip())
        return d
    # normal: low/high (spec unit) truncate further; without truncate = true it must fit min/max
    lo, hi = lo_lim, hi_lim
    if "low" in table or "high" in table:
        if not truncate:
            raise SpecError(f"{where}.low: low/high of a normal distribution truncate it: say "
                            "truncate = true")
        if "low" in table:
            lo = max(lo, conv(_num(f"{where}.low", table["low"])))
        if "high" in table:
            hi = min(hi, conv(_num(f"{where}.high", table["high"])))
        if lo >= hi:
            raise SpecError(f"{where}.low: truncation range [{lo:.6g}, {hi:.6g}] {fmu_unit} is empty")
    if d.b == 0.0:
        if not lo_lim <= d.a <= hi_lim:
            raise SpecError(f"{where}.mean: {d.a:.6g} is outside the FMU's range of {name} "
                            f"[{lo_lim:.6g}, {hi_lim:.6g}]")
        return d
    if (math.isfinite(lo) or math.isfinite(hi)) and not truncate:
        raise SpecError(f"{where}.truncate: a normal distribution reaches beyond the FMU's range of "
                        f"{name} [{lo_lim:.6g}, {hi_lim:.6g}] {fmu_unit}; say truncate = true (samples "
                        "truncated to that range) or use a uniform range".rstrip())
    if truncate and not (math.isfinite(lo) or math.isfinite(hi)):
        raise SpecError(f"{where}.truncate: {name} has no min/max in the FMU and no low/high here, so "
                        "there is nothing to truncate to")
    if truncate:
        from scipy.stats import norm
        mass = norm.cdf((hi - d.a) / d.b) - norm.cdf((lo - d.a) / d.b)
        if mass < 1e-6:
            raise SpecError(f"{where}: the truncation range [{lo:.6g}, {hi:.6g}] {fmu_unit} holds "
                            f"{mass:.2g} of the distribution's probability")
    return made("normal", d.a, d.b, lo, hi)


_CHOICE = re.compile(r"(?:^|[:,])\s*(\d+) ([A-Za-z_][A-Za-z0-9_]*)\b")


def _choice_codes(var) -> dict:
    """The named codes of an Integer choice parameter (the FMUs write them in the description,
    "...: 1 conventional (...), 2 smc (...)", because libcosim drops FMI Enumerations)."""
    return {name.lower(): int(code) for code, name in _CHOICE.findall(var.description or "")}


def _typed_value(where: str, var, value, type_defs: dict):
    """A spec value converted to the type of the FMU variable `var`."""
    t = var.type
    if t == "Real":
        return _num(where, value)
    if t == "Boolean":
        if not isinstance(value, bool):
            raise SpecError(f"{where}: {var.name} is Boolean, got {value!r}")
        return value
    if t == "Integer":
        codes = _choice_codes(var)
        if isinstance(value, str) and codes:
            if value.lower() not in codes:
                raise SpecError(f"{where}: {value!r} is not an item of {var.name} "
                                f"(items: {', '.join(codes)})")
            return codes[value.lower()]
        if isinstance(value, bool) or not isinstance(value, int):
            raise SpecError(f"{where}: {var.name} is Integer, got {value!r}")
        return value
    if t == "Enumeration":
        td = type_defs.get(var.declaredType.name if var.declaredType else None)
        items = {it.name.lower(): int(it.value) for it in (td.items if td else [])}
        if isinstance(value, str):
            if value.lower() not in items:
                raise SpecError(f"{where}: {value!r} is not an item of {var.name} "
                                f"(items: {', '.join(it.name for it in td.items)})")
            return items[value.lower()]
        if isinstance(value, int) and not isinstance(value, bool):
            if items and value not in items.values():
                raise SpecError(f"{where}: {value} is not an item value of {var.name}")
            return value
        raise SpecError(f"{where}: {var.name} is an enumeration, got {value!r}")
    if t == "String":
        if not isinstance(value, str):
            raise SpecError(f"{where}: {var.name} is String, got {value!r}")
        return value
    raise SpecError(f"{where}: {var.name} has unsupported type {t}")


def _settable(where: str, name: str, variables: dict):
    if name not in variables:
        raise _unknown(where, name, [n for n, v in variables.items() if v.causality == "parameter"])
    var = variables[name]
    if var.causality != "parameter":
        raise SpecError(f"{where}: {name} is not a parameter of the FMU (causality {var.causality})")
    return var


MISSION_OUTPUTS = ("cross_track_rmse", "mission_complete", "cross_track_error")


def load(path: str | Path, overrides: dict | None = None) -> Campaign:
    """Reads and checks a spec file; `overrides` replace top-level keys (tests, CLI)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise SpecError(f"spec: {path} does not exist") from None
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"spec: {path} is not valid TOML: {e}") from None
    data.update(overrides or {})
    return check(data, base=path.resolve().parent, spec_path=path)


def check(data: dict, base: Path | None = None, spec_path: Path | None = None) -> Campaign:
    """Checks a spec given as a dict (the parsed TOML)."""
    from fmpy import read_model_description

    base = base or Path.cwd()
    for k in data:
        if k not in TOP_KEYS:
            raise _unknown(k, k, TOP_KEYS)

    fmu_name = data.get("fmu", "AUVMission")
    if not isinstance(fmu_name, str):
        raise SpecError(f"fmu: must be a model name or a path, got {fmu_name!r}")
    fmu = resolve_fmu(fmu_name, data.get("dist"), base)
    if not fmu.is_file():
        hint = " (build it with `cargo xtask dist`)" if fmu_name == "AUVMission" else ""
        raise SpecError(f"fmu: {fmu} does not exist{hint}")
    md = read_model_description(str(fmu))
    if md.coSimulation is None:
        raise SpecError(f"fmu: {fmu} has no Co-Simulation interface")
    variables = {v.name: v for v in md.modelVariables}
    type_defs = {t.name: t for t in md.typeDefinitions}
    defaults = {n: float(v.start) for n, v in variables.items()
                if v.causality == "parameter" and v.type == "Real" and v.start is not None}
    outputs = {n for n, v in variables.items() if v.causality == "output"}
    mode = "mission" if any(o in outputs for o in MISSION_OUTPUTS) else "plant"

    runs = data.get("runs", 100)
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise SpecError(f"runs: must be an integer >= 1, got {runs!r}")
    seed = data.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise SpecError(f"seed: must be an integer >= 0, got {seed!r}")
    workers = data.get("workers")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise SpecError(f"workers: must be an integer >= 1, got {workers!r}")

    # Scenario: the FMU's default experiment unless changed; other keys are FMU parameters.
    scenario = data.get("scenario", {})
    if not isinstance(scenario, dict):
        raise SpecError("scenario: must be a table")
    de = md.defaultExperiment
    default_stop = 2000.0 if mode == "mission" else (float(de.stopTime) if de and de.stopTime else 60.0)
    stop_time = _num("scenario.stop_time", scenario.get("stop_time", default_stop))
    if stop_time <= 0:
        raise SpecError(f"scenario.stop_time: must be > 0 s, got {stop_time}")
    step = _num("scenario.step", scenario.get("step", 1.0 if mode == "mission" else 0.1))
    if step <= 0 or step > stop_time:
        raise SpecError(f"scenario.step: must be in (0, stop_time], got {step}")
    scenario_name = scenario.get("name", "lawnmower" if mode == "mission" else "open loop from trim")
    scenario_values = {}
    for k, v in scenario.items():
        if k in SCENARIO_KEYS:
            continue
        var = _settable(f"scenario.{k}", k, variables)
        scenario_values[k] = _typed_value(f"scenario.{k}", var, v, type_defs)

    # Controllers: a list of labels set into `controller_parameter`, or a table of named sets.
    ctrl_param = data.get("controller_parameter", "controller")
    raw = data.get("controllers")
    controllers: dict = {}
    if raw is None:
        controllers = {"default": {}}
    elif isinstance(raw, list):
        if not raw:
            raise SpecError("controllers: empty list")
        if ctrl_param not in variables:
            raise SpecError(f"controllers: the FMU has no variable {ctrl_param!r} to select a controller "
                            "(set controller_parameter, or give controllers as tables of parameter values)")
        var = _settable("controller_parameter", ctrl_param, variables)
        for i, label in enumerate(raw):
            if not isinstance(label, str):
                raise SpecError(f"controllers[{i}]: must be a name, got {label!r}")
            if label in controllers:
                raise SpecError(f"controllers[{i}]: {label!r} listed twice")
            controllers[label] = {ctrl_param: _typed_value(f"controllers[{i}]", var, label, type_defs)}
    elif isinstance(raw, dict):
        if not raw:
            raise SpecError("controllers: empty table")
        for label, sets in raw.items():
            if not isinstance(sets, dict):
                raise SpecError(f"controllers.{label}: must be a table of FMU parameter values")
            controllers[label] = {}
            for k, v in sets.items():
                var = _settable(f"controllers.{label}.{k}", k, variables)
                controllers[label][k] = _typed_value(f"controllers.{label}.{k}", var, v, type_defs)
    else:
        raise SpecError(f"controllers: must be a list of names or a table, got {raw!r}")

    params = data.get("parameters", {})
    if not isinstance(params, dict):
        raise SpecError("parameters: must be a table")
    dists = []
    derived_from = {}
    for name, table in params.items():
        if name in DERIVED:
            target = DERIVED[name]
            if target not in variables:
                raise SpecError(f"parameters.{name}: the FMU has no parameter {target} to derive it into")
            if target in params or target in scenario_values:
                raise SpecError(f"parameters.{name}: sets {target}, which is "
                                f"{'sampled' if target in params else 'set in scenario'} too; keep one")
            missing = [k for k in ("m", "g") if k not in defaults]
            if missing:
                raise SpecError(f"parameters.{name}: the FMU has no Real parameter {', '.join(missing)} "
                                f"(needed for B = m g + g grams / 1000)")
            for k in ("m", "g"):
                derived_from[k] = ("sampled" if k in params else
                                   f"{scenario_values[k]:g} (scenario)" if k in scenario_values else
                                   f"{defaults[k]:g} (FMU default)")
            dists.append(_distribution(name, table, None))
            continue
        var = _settable(f"parameters.{name}", name, variables)
        if var.type != "Real":
            raise SpecError(f"parameters.{name}: only Real parameters can be sampled ({name} is {var.type})")
        for label, sets in controllers.items():
            if name in sets:
                raise SpecError(f"parameters.{name}: also set by controllers.{label}; keep one")
        if name in scenario_values:
            raise SpecError(f"parameters.{name}: also set in scenario; keep one")
        dists.append(_distribution(name, table, defaults.get(name), var, md))
    for name, v in scenario_values.items():
        var = variables[name]
        if var.type == "Real":
            lo, hi = _limits(var)
            if not lo <= v <= hi:
                raise SpecError(f"scenario.{name}: {v:g} is outside the FMU's range [{lo:.6g}, {hi:.6g}]")
    _check_derived(dists, scenario_values, defaults, variables)

    design = data.get("sampling", "random")
    if design not in sampling.KINDS:
        raise SpecError(f"sampling: must be one of {', '.join(sampling.KINDS)}, got {design!r}")
    sens = data.get("sensitivity")
    base_samples = None
    if sens is not None:
        if not isinstance(sens, dict) or set(sens) - {"method"}:
            raise SpecError("sensitivity: must be a table { method = \"sobol\" }")
        method = sens.get("method")
        if method not in SENSITIVITY_METHODS:
            raise SpecError(f"sensitivity.method: must be one of {', '.join(SENSITIVITY_METHODS)}, got {method!r}")
        if not dists:
            raise SpecError("sensitivity: no parameters are sampled")
        if "sampling" in data and design != "saltelli":
            raise SpecError(f"sampling: Sobol' indices need sampling = \"saltelli\", got {design!r}")
        design = "saltelli"
        base_samples = runs
        runs = runs * (len(dists) + 2)
        sens = method
    elif design == "saltelli":
        raise SpecError("sampling: saltelli is the design of sensitivity = { method = \"sobol\" }; set that")

    criteria, require_complete = _criteria(data.get("criteria", {}), mode, variables, md)

    rep = data.get("report", {})
    if not isinstance(rep, dict) or set(rep) - {"worst_runs"}:
        raise SpecError("report: must be a table { worst_runs = 3 }")
    worst = rep.get("worst_runs", 3)
    if isinstance(worst, bool) or not isinstance(worst, int) or not 0 <= worst <= 20:
        raise SpecError(f"report.worst_runs: must be an integer in 0..20, got {worst!r}")

    inject = data.get("inject_failure_at", [])
    if not isinstance(inject, list) or any(isinstance(i, bool) or not isinstance(i, int) for i in inject):
        raise SpecError(f"inject_failure_at: must be a list of sample ids, got {inject!r}")
    for i in inject:
        if not 0 <= i < runs:
            raise SpecError(f"inject_failure_at: sample {i} is not in 0..{runs - 1}")

    output = data.get("output")
    if output is not None and not isinstance(output, str):
        raise SpecError(f"output: must be a directory name, got {output!r}")

    return Campaign(
        fmu=fmu.resolve(), runs=runs, seed=seed, scenario_name=str(scenario_name), stop_time=stop_time,
        step=step, scenario_values=scenario_values, controllers=controllers, distributions=dists,
        inject_failure_at=sorted(set(inject)), output=(base / output) if output else None,
        workers=workers, mode=mode, defaults=defaults, spec_path=spec_path, sampling=design,
        criteria=criteria, require_complete=require_complete, sensitivity=sens,
        base_samples=base_samples, worst_runs=worst, derived_from=derived_from,
    )


def _check_derived(dists: list, scenario_values: dict, defaults: dict, variables: dict) -> None:
    """B from buoyancy_excess_g stays within B's min/max over the extremes of m, g and grams."""
    by = {d.name: d for d in dists}
    if "buoyancy_excess_g" not in by:
        return
    def rng(k):
        if k in by:
            return by[k].bounds()
        v = scenario_values.get(k, defaults.get(k))
        return v, v
    values = [m * g + g * grams / 1000.0 for m in rng("m") for g in rng("g")
              for grams in by["buoyancy_excess_g"].bounds()]
    lo, hi = _limits(variables["B"])
    if min(values) < lo or max(values) > hi:
        raise SpecError(f"parameters.buoyancy_excess_g: B reaches [{min(values):.6g}, {max(values):.6g}] N, "
                        f"outside the FMU's range of B [{lo:.6g}, {hi:.6g}] N")


def _criteria(raw, mode: str, variables: dict, md) -> tuple[list, bool]:
    if not isinstance(raw, dict):
        raise SpecError("criteria: must be a table such as { cross_track_rmse = { max = 2.0, unit = \"m\" } }")
    out = []
    require_complete = mode == "mission"  # an unfinished survey is a failed run unless said otherwise
    for name, c in raw.items():
        where = f"criteria.{name}"
        if name == "completed":
            if not isinstance(c, bool):
                raise SpecError(f"{where}: must be true or false (whether a run must complete the mission)")
            if c and mode != "mission":
                raise SpecError(f"{where}: the FMU has no mission to complete")
            require_complete = c
            continue
        if name not in METRIC_UNITS:
            raise _unknown(where, name, [*METRIC_UNITS, "completed"])
        if not isinstance(c, dict) or not c:
            raise SpecError(f"{where}: must be a table such as {{ max = 2.0, unit = \"m\" }}")
        for k in c:
            if k not in CRITERION_KEYS:
                raise _unknown(f"{where}.{k}", k, CRITERION_KEYS)
        if "max" not in c and "min" not in c:
            raise SpecError(f"{where}: give max and/or min")
        unit = c.get("unit")
        var = variables.get(name)
        target = units.fmu_unit(md, var) if var is not None else units.TABLE[METRIC_UNITS[name]]
        target = target or units.TABLE[METRIC_UNITS[name]]
        try:
            u, conv = units.converter(unit, target, f"{where}.unit", name)
        except units.UnitError as e:
            raise SpecError(f"{where}.unit: {e}") from None
        bounds = {k: conv(_num(f"{where}.{k}", c[k])) for k in ("max", "min") if k in c}
        if "max" in bounds and "min" in bounds and bounds["min"] > bounds["max"]:
            raise SpecError(f"{where}.min: {c['min']} > max = {c['max']}")
        shown = unit or METRIC_UNITS[name]
        out.append(Criterion(name, bounds.get("max"), bounds.get("min"), shown, units.scale(unit, target)))
    return out, require_complete
