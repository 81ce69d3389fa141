"""Sweep files: which pipeline runs, with which --set arguments, on which seeds.

A sweep file (YAML, `sweep: 1`) names a pipeline, named configurations and/or
a grid of --set arguments, the seeds and the metrics to tabulate; every
(configuration, seed) pair is one cell, one `mspipe run`. See
docs/sweeps.md for the format. Errors name the file and the key.
"""

import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

FORMAT_VERSION = 1
_NAME = re.compile(r"^[A-Za-z0-9_.+=-]+$")
_TOP_KEYS = {"sweep", "name", "description", "pipeline", "configurations", "grid", "set", "seeds",
             "seed_parameter", "accept_exit_codes", "metrics", "timeout_s", "table"}
_CONFIG_KEYS = {"pipeline", "set"}
_METRIC_KEYS = {"key", "label", "scale", "digits", "better", "equals", "text", "when", "ratio_to"}


class SweepError(ValueError):
    """A sweep file that cannot be run: the message names the file and the key."""


@dataclass(frozen=True)
class Metric:
    key: str                 # metrics.json key
    label: str               # column title
    scale: float = 1.0       # shown value = value x scale (e.g. 1000: m -> mm)
    digits: int = 2
    better: str = "lower"    # lower | higher: which end is the worst
    equals: str = None       # a string metric: the fraction of runs where it has this value
    text: bool = False       # shown as it is per seed, summarised as counts of each value
    when: str = None         # counted only in runs that have this metric key
    # Also tabulated as a ratio to a reference configuration on the same seed: a
    # configuration name, or grid values to substitute ((("interruption", "none"),):
    # each configuration against itself with that grid value).
    ratio_to: object = None

    def value(self, metrics):
        """The cell's value (None when the run has no such metric, or lacks `when`)."""
        if self.key not in metrics or (self.when is not None and self.when not in metrics):
            return None
        v = metrics[self.key]
        if self.text:
            return str(v)
        if self.equals is not None:
            return 1.0 if str(v) == self.equals else 0.0
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return None
        return float(v) * self.scale


@dataclass(frozen=True)
class Configuration:
    name: str
    pipeline: str                              # relative to the repository root
    set: tuple = field(default_factory=tuple)  # (name, value) pairs, in order
    base: str = ""                             # its entry under `configurations`
    grid: tuple = ()                           # its grid values, (name, value) pairs


@dataclass(frozen=True)
class Sweep:
    path: str
    name: str
    description: str
    configurations: tuple
    seeds: tuple
    seed_parameter: str
    accept_exit_codes: tuple
    metrics: tuple
    timeout_s: float
    table: str  # a copy of the Markdown tables (e.g. beside a docs page), relative to the root; "" none

    def cells(self):
        """Every (configuration, seed), configurations in file order."""
        return [(c, s) for c in self.configurations for s in self.seeds]

    def configuration(self, name):
        for c in self.configurations:
            if c.name == name:
                return c
        raise KeyError(name)

    def reference(self, configuration, metric):
        """The configuration `metric.ratio_to` compares `configuration` with (None: no ratio)."""
        if metric.ratio_to is None:
            return None
        if isinstance(metric.ratio_to, str):
            return self.configuration(metric.ratio_to)
        wanted = dict(configuration.grid)
        wanted.update(dict(metric.ratio_to))
        for c in self.configurations:
            if c.base == configuration.base and dict(c.grid) == wanted:
                return c
        raise KeyError(metric.ratio_to)

    def arguments(self, configuration, seed):
        """The --set arguments of one cell (the seed last)."""
        args = []
        for k, v in configuration.set:
            args += ["--set", f"{k}={v}"]
        return args + ["--set", f"{self.seed_parameter}={seed}"]


def _fail(path, where, why):
    raise SweepError(f"{path}: {where}: {why}")


def _set_value(path, where, v):
    """A --set value as mspipe reads it: scalars as text, lists in flow style."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float, str)):
        return str(v)
    if isinstance(v, list) and all(isinstance(x, (int, float, str)) and not isinstance(x, bool) for x in v):
        return "[" + ",".join(str(x) for x in v) + "]"
    _fail(path, where, f"value {v!r} is not a scalar or a list of scalars")


def _set_map(path, where, m):
    if m is None:
        return []
    if not isinstance(m, dict):
        _fail(path, where, f"must be a map of pipeline arguments, not {type(m).__name__}")
    out = []
    for k, v in m.items():
        if not isinstance(k, str) or not re.match(r"^[A-Za-z_][A-Za-z0-9_]*$", k):
            _fail(path, f"{where}.{k}", "not a pipeline argument name")
        out.append((k, _set_value(path, f"{where}.{k}", v)))
    return out


def parse_seeds(path, v):
    """A list of integers, or 'A-B' (inclusive), or one integer."""
    if isinstance(v, bool):
        _fail(path, "seeds", f"{v!r} is not a seed")
    if isinstance(v, int):
        return (v,)
    if isinstance(v, str):
        m = re.match(r"^\s*(\d+)\s*-\s*(\d+)\s*$", v)
        if not m or int(m.group(1)) > int(m.group(2)):
            _fail(path, "seeds", f"'{v}' is not a range A-B with A <= B")
        return tuple(range(int(m.group(1)), int(m.group(2)) + 1))
    if isinstance(v, list) and v and all(isinstance(s, int) and not isinstance(s, bool) for s in v):
        if len(set(v)) != len(v):
            _fail(path, "seeds", "a seed is listed twice")
        return tuple(v)
    _fail(path, "seeds", f"{v!r} is not a list of integers or a range 'A-B'")


def load(path, root=None):
    """Reads and checks a sweep file. `root`: the repository root pipelines are relative to."""
    path = str(path)
    root = Path(root) if root else Path(__file__).resolve().parents[2]
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except OSError as e:
        raise SweepError(f"{path}: cannot read the sweep file: {e.strerror}") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark else path
        raise SweepError(f"{where}: not YAML: {getattr(e, 'problem', e)}") from None
    if not isinstance(doc, dict):
        raise SweepError(f"{path}: a sweep file is a map (sweep: 1, name, pipeline, ...)")
    unknown = sorted(set(doc) - _TOP_KEYS)
    if unknown:
        _fail(path, unknown[0], "unknown key (known: " + ", ".join(sorted(_TOP_KEYS)) + ")")
    if doc.get("sweep") != FORMAT_VERSION:
        _fail(path, "sweep", f"format version {doc.get('sweep')!r}; this workflow reads {FORMAT_VERSION}")
    name = doc.get("name")
    if not isinstance(name, str) or not _NAME.match(name):
        _fail(path, "name", f"{name!r} must be a non-empty name of letters, digits and _.+=-")

    def pipeline_of(where, p):
        if not isinstance(p, str) or not p:
            _fail(path, where, "must name a pipeline file (relative to the repository root)")
        if not (root / p).is_file():
            _fail(path, where, f"pipeline '{p}' does not exist (under {root})")
        return p

    default_pipeline = doc.get("pipeline")
    if default_pipeline is not None:
        default_pipeline = pipeline_of("pipeline", default_pipeline)
    common = _set_map(path, "set", doc.get("set"))

    named = doc.get("configurations")
    if named is None:
        named = {"default": {}}
    if not isinstance(named, dict) or not named:
        _fail(path, "configurations", "must be a non-empty map: name -> {pipeline, set}")
    base = []
    for cname, c in named.items():
        where = f"configurations.{cname}"
        if not isinstance(cname, str) or not _NAME.match(cname):
            _fail(path, where, "a configuration name is letters, digits and _.+=-")
        c = c or {}
        if not isinstance(c, dict):
            _fail(path, where, "must be a map with 'pipeline' and/or 'set'")
        bad = sorted(set(c) - _CONFIG_KEYS)
        if bad:
            _fail(path, f"{where}.{bad[0]}", "unknown key (known: pipeline, set)")
        p = pipeline_of(f"{where}.pipeline", c["pipeline"]) if "pipeline" in c else default_pipeline
        if p is None:
            _fail(path, where, "no pipeline: give 'pipeline' here or at the top")
        base.append((cname, p, _set_map(path, f"{where}.set", c.get("set"))))

    grid = doc.get("grid") or {}
    if not isinstance(grid, dict):
        _fail(path, "grid", "must be a map: argument -> list of values")
    axes = []
    for k, values in grid.items():
        if not isinstance(values, list) or not values:
            _fail(path, f"grid.{k}", "must be a non-empty list of values")
        axes.append([(k, _set_value(path, f"grid.{k}", v)) for v in values])
        _set_map(path, "grid", {k: values[0]})  # the argument name's check
    configurations = []
    for cname, p, sets in base:
        for combo in itertools.product(*axes) if axes else [()]:
            label = "+".join([cname] * (cname != "default" or not combo) + [f"{k}={v}" for k, v in combo])
            label = re.sub(r"[^A-Za-z0-9_.+=-]", "_", label)
            merged = dict(common)
            merged.update(dict(sets))
            merged.update(dict(combo))
            configurations.append(Configuration(label, p, tuple(merged.items()), cname, tuple(combo)))
    names = [c.name for c in configurations]
    if len(set(names)) != len(names):
        _fail(path, "configurations", "two configurations have the same name")

    seeds = parse_seeds(path, doc.get("seeds", 1))
    seed_parameter = doc.get("seed_parameter", "seed")
    if not isinstance(seed_parameter, str) or not seed_parameter:
        _fail(path, "seed_parameter", "must name the pipeline argument the seed goes to")
    for c in configurations:
        if any(k == seed_parameter for k, _ in c.set):
            _fail(path, f"configurations.{c.name}", f"sets '{seed_parameter}', the seed parameter")
    accept = doc.get("accept_exit_codes", [0, 3])
    if not isinstance(accept, list) or not all(isinstance(a, int) and 0 <= a < 256 for a in accept):
        _fail(path, "accept_exit_codes", f"{accept!r} must be a list of exit codes 0-255")

    metrics = []
    for i, m in enumerate(doc.get("metrics") or []):
        where = f"metrics[{i}]"
        if isinstance(m, str):
            m = {"key": m}
        if not isinstance(m, dict) or not isinstance(m.get("key"), str):
            _fail(path, where, "must be a metric key or a map with 'key'")
        bad = sorted(set(m) - _METRIC_KEYS)
        if bad:
            _fail(path, f"{where}.{bad[0]}", "unknown key (known: " + ", ".join(sorted(_METRIC_KEYS)) + ")")
        better = m.get("better", "higher" if "equals" in m else "lower")
        if better not in ("lower", "higher"):
            _fail(path, f"{where}.better", f"'{better}' must be lower or higher")
        scale = m.get("scale", 1.0)
        digits = m.get("digits", 2)
        if isinstance(scale, bool) or not isinstance(scale, (int, float)) or scale == 0:
            _fail(path, f"{where}.scale", f"{scale!r} must be a nonzero number")
        if isinstance(digits, bool) or not isinstance(digits, int) or not 0 <= digits <= 9:
            _fail(path, f"{where}.digits", f"{digits!r} must be an integer 0-9")
        equals = m.get("equals")
        text = m.get("text", False)
        if not isinstance(text, bool):
            _fail(path, f"{where}.text", f"{text!r} must be true or false")
        if text and equals is not None:
            _fail(path, where, "'text' and 'equals' exclude each other")
        when = m.get("when")
        if when is not None and not isinstance(when, str):
            _fail(path, f"{where}.when", f"{when!r} must be a metric key")
        ratio_to = m.get("ratio_to")
        if ratio_to is not None:
            if text or equals is not None:
                _fail(path, f"{where}.ratio_to", "a ratio needs a numeric metric (not text or equals)")
            names = [c.name for c in configurations]
            if isinstance(ratio_to, str):
                if ratio_to not in names:
                    _fail(path, f"{where}.ratio_to", f"'{ratio_to}' is not a configuration (" + ", ".join(names) + ")")
            elif isinstance(ratio_to, dict) and ratio_to:
                for k, v in ratio_to.items():
                    if k not in grid or _set_value(path, f"{where}.ratio_to.{k}", v) not in [
                            _set_value(path, f"grid.{k}", x) for x in grid[k]]:
                        _fail(path, f"{where}.ratio_to.{k}", f"{v!r} is not a value of grid.{k}")
                ratio_to = tuple((k, _set_value(path, f"{where}.ratio_to.{k}", v)) for k, v in ratio_to.items())
            else:
                _fail(path, f"{where}.ratio_to", "must be a configuration name or a map of grid values")
        metrics.append(Metric(m["key"], str(m.get("label", m["key"])), float(scale), digits, better,
                              None if equals is None else str(equals), text, when, ratio_to))
    if not metrics:
        _fail(path, "metrics", "name at least one metric to tabulate")
    timeout = doc.get("timeout_s", 3600)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or timeout <= 0:
        _fail(path, "timeout_s", f"{timeout!r} must be a positive number of seconds")
    table = doc.get("table", "")
    if not isinstance(table, str) or (table and (table.startswith("/") or ".." in Path(table).parts)):
        _fail(path, "table", f"{table!r} must be a path inside the repository")
    return Sweep(path, name, str(doc.get("description", "")), tuple(configurations), seeds, seed_parameter,
                 tuple(accept), tuple(metrics), float(timeout), table)
