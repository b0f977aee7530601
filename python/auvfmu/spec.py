"""Campaign specs: reading, checking against the FMU's modelDescription, drawing the samples.

A spec is a TOML file (see campaigns/*.toml and README "Campaigns"). Every check happens here,
before any run, and a failure is a :class:`SpecError` naming the offending field, e.g.
``parameters.X_uu.low: 3 > high = 2``.

Samples are drawn up front with ``numpy.random.default_rng(seed)``: one draw of ``runs`` values
per parameter, parameters in the order the spec lists them. A sample is then a plain dict of
numbers, and the campaign's results depend only on the spec, never on how many workers ran it.
"""

from __future__ import annotations

import difflib
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# Derived parameters: a name the spec may sample that is not an FMU variable, and how it maps
# onto FMU parameters. buoyancy_excess_g is B - W in grams: B = m g + g * grams / 1000.
DERIVED = {
    "buoyancy_excess_g": "B",
}

UNITS = {
    # unit -> factor to the FMU's SI unit
    "m": 1.0, "mm": 1e-3, "cm": 1e-2,
    "rad": 1.0, "deg": math.pi / 180.0,
    "m/s": 1.0, "kn": 1852.0 / 3600.0,
    "kg": 1.0, "g": 1e-3, "N": 1.0,
    "rad/s": 1.0, "deg/s": math.pi / 180.0,
}

TOP_KEYS = {"fmu", "dist", "runs", "seed", "controllers", "controller_parameter", "scenario",
            "parameters", "inject_failure_at", "output", "workers"}
DIST_KEYS = {"dist", "low", "high", "mean", "std", "percent", "unit"}
SCENARIO_KEYS = {"name", "stop_time", "step"}

ROOT = Path(__file__).resolve().parents[2]


class SpecError(ValueError):
    """A spec that cannot run; the message starts with the field's name."""


@dataclass(frozen=True)
class Distribution:
    """A parameter's distribution in the FMU's unit (already converted from the spec's)."""
    name: str
    kind: str  # "uniform" or "normal"
    a: float  # uniform: low; normal: mean
    b: float  # uniform: high; normal: std

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        if self.kind == "uniform":
            return rng.uniform(self.a, self.b, size=n)
        return rng.normal(self.a, self.b, size=n)


@dataclass
class Campaign:
    """A checked spec."""
    fmu: Path
    runs: int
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

    @property
    def sampled_names(self) -> list[str]:
        return [d.name for d in self.distributions]

    def samples(self) -> list[dict]:
        """The campaign's samples: [{parameter: value}] in the FMU's units, derived ones included."""
        rng = np.random.default_rng(self.seed)
        columns = {d.name: d.draw(rng, self.runs) for d in self.distributions}
        out = []
        for i in range(self.runs):
            s = {name: float(col[i]) for name, col in columns.items()}
            if "buoyancy_excess_g" in s:
                m = s.get("m", self.defaults.get("m"))
                g = s.get("g", self.defaults.get("g"))
                s["B"] = m * g + g * s["buoyancy_excess_g"] / 1000.0
            out.append(s)
        return out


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


def _distribution(name: str, table, default: float | None) -> Distribution:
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
    if name == "buoyancy_excess_g":
        if unit not in (None, "g"):
            raise SpecError(f"{where}.unit: buoyancy_excess_g is in grams, got {unit!r}")
        factor = 1.0
    elif unit is None:
        factor = 1.0
    elif unit in UNITS:
        factor = UNITS[unit]
    else:
        raise SpecError(f"{where}.unit: unknown unit {unit!r} (known: {', '.join(UNITS)})")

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
            return Distribution(name, "uniform", default - span, default + span)
        if "std" in table:
            raise SpecError(f"{where}: give either percent or std, not both")
        mean = _num(f"{where}.mean", table["mean"]) if "mean" in table else default
        return Distribution(name, "normal", mean, abs(default) * pct / 100.0)

    if kind == "uniform":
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
        return Distribution(name, "uniform", low * factor, high * factor)

    for k in ("low", "high"):
        if k in table:
            raise SpecError(f"{where}.{k}: not used by a normal distribution (mean, std or percent)")
    if "std" not in table:
        raise SpecError(f"{where}.std: missing (a normal distribution needs std, or percent)")
    std = _num(f"{where}.std", table["std"])
    if std < 0:
        raise SpecError(f"{where}.std: must be >= 0, got {std}")
    if "mean" in table:
        mean = _num(f"{where}.mean", table["mean"]) * factor
    elif default is not None:
        mean = default
    else:
        raise SpecError(f"{where}.mean: missing ({name} has no default)")
    return Distribution(name, "normal", mean, std * factor)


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
    for name, table in params.items():
        if name in DERIVED:
            target = DERIVED[name]
            if target not in variables:
                raise SpecError(f"parameters.{name}: the FMU has no parameter {target} to derive it into")
            if target in params:
                raise SpecError(f"parameters.{name}: sets {target}, which is sampled too; keep one")
            missing = [k for k in ("m", "g") if k not in defaults]
            if missing:
                raise SpecError(f"parameters.{name}: the FMU has no Real parameter {', '.join(missing)} "
                                f"(needed for B = m g + g grams / 1000)")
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
        dists.append(_distribution(name, table, defaults.get(name)))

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
        workers=workers, mode=mode, defaults=defaults, spec_path=spec_path,
    )
