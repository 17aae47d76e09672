"""YAML configs -> frozen, typed specs. Every error names the key path and what is valid.

A chart config (see ``configs/`` for commented examples)::

    title: "..."                 # free text, stored in the output
    form: zhang2018              # physical | zhang2018 | insperger2013 (models.FORMS)
    preset: zhang2018            # optional: system parameters and tau of docs/models.md section 3
    parameters: {A: 0.0}         # fixed values, in the names and units of the form
    chart:
      x: {name: P, start: 0, stop: 60, num: 401}
      y: {name: D, start: 0, stop: 10, num: 401}
      panels: {name: A, values: [0.0, 0.4]}   # or a list of mappings, one per panel
      markers: [{label: M, P: 20, D: 3.333}]
      dcurves: true              # D-subdivision curves (x and y the P and D gains)
      taylor: false              # PD boundary of the first-order Taylor approximation
      zoom: [[2, 4, 1, 3]]       # extra windows [x0, x1, y0, y1], each its own grid,
                                 # or {window: [x0, x1, y0, y1], panel: 0} for one panel
    plot: {style: decay, counts: false}
"""

from __future__ import annotations

import difflib
import math
import os
from collections.abc import Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .. import controllers, models
from ..models import forms
from . import yamlio

MAX_AXIS_POINTS = 20001
"""More points than this on one axis is almost certainly a typo (and would not fit)."""
MAX_INTEGER = 10**9
"""The largest count a config may give where no tighter bound is stated."""
MAX_CONFIG_BYTES = 2**20
"""A config larger than this is not a config."""
MAX_WINDOWS = 64
"""Panels, or zoom windows, of one chart (each is a grid of its own)."""


class ConfigError(ValueError):
    """Bad input in a config: ``path`` is the dotted key path, ``message`` what is valid."""

    def __init__(self, path: str, message: str):
        super().__init__(f"{path}: {message}" if path else message)
        self.path = path
        self.message = message


@dataclass(frozen=True)
class Axis:
    """A swept parameter: ``num`` points from ``start`` to ``stop`` (inclusive), or the
    ``listed`` values in their order (then start, stop and num are the first, the last
    and their count). Chart and basin axes, hopf and tau-crit sweeps and simulate.vary
    are all axes."""

    name: str
    start: float
    stop: float
    num: int
    listed: tuple[float, ...] = ()

    @property
    def values(self) -> np.ndarray:
        return (np.array(self.listed) if self.listed
                else np.linspace(self.start, self.stop, self.num))


@dataclass(frozen=True)
class Marker:
    """A labelled point drawn on the chart, in axis units."""

    label: str
    x: float
    y: float


@dataclass(frozen=True)
class PlotSpec:
    """How ``plotting`` draws a chart (no effect on the numbers)."""

    style: str = "decay"  # decay: colour = decay rate in the stable domain; shade: grey
    counts: bool = False  # label each domain with its number of unstable roots
    columns: int = 3
    views: str = "all"  # all: the main grid, then the windows; zoom: the windows only
    omega: bool = False  # mark omega where the D-curves meet the zero-root line


@dataclass(frozen=True)
class ChartSpec:
    """A fully resolved stability chart: every parameter of ``form`` is fixed, swept
    on ``x``/``y``, or set per panel."""

    title: str
    form: str
    fixed: Mapping[str, float]
    x: Axis
    y: Axis
    panels: tuple[Mapping[str, float], ...]
    markers: tuple[Marker, ...] = ()
    dcurves: bool = False
    taylor: bool = False
    plot: PlotSpec = field(default_factory=PlotSpec)
    preset: str | None = None
    zoom: tuple[tuple[float, float, float, float], ...] = ()
    zoom_panels: tuple[tuple[int, ...], ...] = ()  # per window, its panels (empty: all)
    panel_labels: tuple[str, ...] = ()
    model: str = models.DEFAULT
    controller: str = controllers.DEFAULT

    def model_object(self) -> models.Model:
        return models.get(self.model)

    def views(self) -> list[tuple[Axis, Axis]]:
        """The main (x, y) grid, then one grid per zoom window (same numbers of points)."""
        out = [(self.x, self.y)]
        for x0, x1, y0, y1 in self.zoom:
            out.append((Axis(self.x.name, x0, x1, self.x.num),
                        Axis(self.y.name, y0, y1, self.y.num)))
        return out

    def view_panels(self, view: int) -> tuple[int, ...]:
        """The panels a view covers: all on the main grid and on a window given as a
        list, one on a window given with ``panel``."""
        covers = self.zoom_panels[view - 1] if view and self.zoom_panels else ()
        return covers or tuple(range(len(self.panels)))

    def panel_names(self) -> tuple[str, ...]:
        return tuple(self.panels[0]) if self.panels and self.panels[0] else ()

    def point_values(self, panel: int) -> dict[str, float]:
        """The fixed values together with those of one panel."""
        return {**self.fixed, **self.panels[panel]}

    def to_dict(self) -> dict[str, Any]:
        """A plain, JSON-serialisable form (stored in the output; hashed for resume)."""
        from dataclasses import asdict

        d = asdict(self)
        d["fixed"] = dict(self.fixed)
        d["panels"] = [dict(p) for p in self.panels]
        return without_default_controller(d)


POSITIVE = {name for m in models.models() for name, p in models.get(m).parameters.items()
            if p.positive} | {"tau"}
"""Parameters that must be > 0 wherever they are set (declared by the models)."""


def model_of(raw: Mapping, job: str) -> models.Model:
    """The config's ``model:`` (default: the single-link model of every older config),
    which ``balance <job>`` must analyse."""
    name = raw.get("model", models.DEFAULT)
    names = models.models()
    if not _known(name, names):
        raise ConfigError("model", _choice_message(name, names))
    model = models.get(name)
    if job not in model.analyses:
        raise ConfigError("model", f"balance {job} does not analyse the {name} model yet "
                                   f"(it has: {', '.join(model.analyses)})")
    return model


def controller_of(raw: Mapping, model: models.Model, job: str | None) -> str:
    """The config's ``controller:`` -- a name, or a mapping ``{kind: name, ...}`` with the
    controller's own parameters -- checked against the registry, the model and the job
    (default: the model's own, the continuous delayed PDA feedback of every older
    config; ``job`` None: any job). Returns its name."""
    node = raw.get("controller", controllers.DEFAULT)
    path = "controller"
    if isinstance(node, Mapping):
        _check_keys(node, ("kind",), path)
        if "kind" not in node:
            raise ConfigError(path, f"needs kind: one of {', '.join(controllers.names())}")
        node, path = node["kind"], "controller.kind"
    if not _known(node, controllers.names()):
        raise ConfigError(path, _choice_message(node, controllers.names()))
    name = str(node)
    ctrl = controllers.get(name)
    if job is not None and job not in ctrl.analyses:
        raise ConfigError(path, f"balance {job} does not analyse the {name} controller (it "
                                f"has: {', '.join(ctrl.analyses)})")
    return name


def without_default_controller(d: dict[str, Any]) -> dict[str, Any]:
    """A spec's plain form without ``controller`` where it is the default: the stored
    spec, and so the resume fingerprint, of every older config stay as they were."""
    if d.get("controller") == controllers.DEFAULT:
        del d["controller"]
    return d


def matrix_value(value, path: str, m: int = 2) -> list | float:
    """A matrix parameter as a config gives it: an m x m nested list of numbers, m
    numbers (the diagonal) or one number (times the identity)."""
    what = (f"a {m} x {m} matrix [[{', '.join(['..'] * m)}], ...], a diagonal of {m} "
            f"numbers [{', '.join(['..'] * m)}] or a number")
    if isinstance(value, list):
        if len(value) != m:
            raise ConfigError(path, f"must be {what} (got a list of {len(value)})")
        if all(isinstance(row, list) for row in value):
            if any(len(row) != m for row in value):
                raise ConfigError(path, f"must be {what} (a row has not {m} entries)")
            return [[_number(x, f"{path}[{i + 1},{j + 1}]") for j, x in enumerate(row)]
                    for i, row in enumerate(value)]  # an entry is named as its parameter
        return [_number(x, f"{path}[{i + 1},{i + 1}]") for i, x in enumerate(value)]
    if isinstance(value, Mapping):
        raise ConfigError(path, f"must be {what} (got a mapping)")
    return _number(value, path)


def given_parameters(model: models.Model, params: Mapping, names, path: str) -> dict:
    """The ``parameters:`` of a config (``path`` their key): each name among ``names``
    or the model's matrices, each value checked; matrices given whole become their
    entries (:meth:`Model.expand`)."""
    valid = (*names, *model.matrices)
    given: dict[str, float] = {}
    for key in params:
        stem = model.stem(str(key))
        if stem != key and stem in params and key in valid:
            raise ConfigError(f"{path}.{key}", f"is also set by {path}.{stem} (give the "
                                               f"matrix or its entries, not both)")
    for key, value in params.items():
        where = f"{path}.{key}"
        if key not in valid:
            raise ConfigError(where, _suggest(key, valid))
        if key in model.matrices:
            given.update(model.expand(key, matrix_value(value, where, model.joints)))
        else:
            given[str(key)] = _param_value(key, value, where)
    return {k: float(v) for k, v in given.items()}


TOP_KEYS = ("title", "model", "controller", "form", "preset", "parameters", "chart", "plot",
            "runner")
CHART_KEYS = ("x", "y", "panels", "markers", "dcurves", "taylor", "zoom")
AXIS_KEYS = ("name", "start", "stop", "num")
PLOT_STYLES = ("decay", "shade")


def key_of(path: str, name: str | None) -> str:
    """The key path of parameter ``name`` under ``path`` (``path`` itself if no name)."""
    return f"{path}.{name}" if name else path


@contextmanager
def evaluating(path: str):
    """The model evaluated at a config's values: a numerical failure (a singular mass
    matrix, an overflow at an extreme value) is a :class:`ConfigError` at ``path``."""
    try:
        yield
    except (np.linalg.LinAlgError, ArithmeticError) as exc:
        raise ConfigError(path, f"the model cannot be evaluated at these values "
                                f"({type(exc).__name__}: {exc}); an extreme value?") from None


def _known(value, choices) -> bool:
    """``value in choices`` for a name given in a config (a list or a mapping is never a
    name: it gets the error line, not a TypeError)."""
    return isinstance(value, str | int | float) and value in choices


def _closest(value, choices) -> str | None:
    """The valid choice a typo most likely meant (case-insensitive first), or None."""
    text = str(value)
    by_lower = {str(c).lower(): str(c) for c in choices}
    if text.lower() in by_lower and by_lower[text.lower()] != text:
        return by_lower[text.lower()]
    close = difflib.get_close_matches(text.lower(), list(by_lower), n=1)
    return by_lower[close[0]] if close else None


def _hint(value, choices) -> str:
    close = _closest(value, choices)
    return f"; did you mean '{close}'?" if close else ""


def _suggest(key: str, valid) -> str:
    return f"unknown key (valid: {', '.join(valid)}){_hint(key, valid)}"


def _check_keys(node: Mapping, valid, path: str) -> None:
    for key in node:
        if key not in valid:
            raise ConfigError(f"{path}.{key}" if path else str(key), _suggest(key, valid))


def _mapping(node, path: str) -> Mapping:
    if not isinstance(node, Mapping):
        raise ConfigError(path, f"must be a mapping of keys to values (got {_show(node)})")
    return node


def _show(value) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return str(value)


def _number(value, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(path, f"must be a number (got {_show(value)})")
    try:
        v = float(value)
    except OverflowError:  # an integer of hundreds of digits
        raise ConfigError(path, f"must be a finite number (got an integer of "
                                f"{len(str(abs(value)))} digits)") from None
    if not math.isfinite(v):
        raise ConfigError(path, f"must be a finite number (got {value})")
    return v


def title_of(raw: Mapping) -> str:
    """The config's ``title``: text (default empty)."""
    title = raw.get("title", "")
    if not isinstance(title, str):
        raise ConfigError("title", f"must be text (got {_show(title)})")
    return title


def _boolean(value, path: str) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(path, f"must be true or false (got {_show(value)})")
    return value


# -- declarative field types ----------------------------------------------------------

class Field:
    """A config value: ``parse(value, path)`` checks and converts it, ``default`` stands
    in when the key is absent (REQUIRED: the key must be given; ``missing`` says what)."""

    REQUIRED: Any = object()

    def __init__(self, default: Any = REQUIRED, missing: str = ""):
        self.default, self.missing = default, missing

    def parse(self, value, path: str):
        return value


class Number(Field):
    """A finite number (YAML 1.1's 1e7 included), optionally positive."""

    def __init__(self, default: Any = Field.REQUIRED, *, positive: bool = False,
                 units: str = "", missing: str = "", hi: float | None = None, why: str = "",
                 lo: float | None = None):
        super().__init__(default, missing)
        self.positive, self.units, self.hi, self.why, self.lo = positive, units, hi, why, lo

    def parse(self, value, path: str) -> float:
        v = _number(value, path)
        if self.positive and v <= 0:
            raise ConfigError(path, f"must be positive ({self.units}; got {v:g})" if self.units
                              else f"must be positive (got {v:g})")
        units = f" {self.units}" if self.units else ""
        if self.hi is not None and v > self.hi:
            raise ConfigError(path, f"must be at most {self.hi:g}{units}{self.why} (got {v:g})")
        if self.lo is not None and v < self.lo:
            raise ConfigError(path, f"must be at least {self.lo:g}{units} (got {v:g})")
        return v


class Integer(Field):
    """An integer from ``lo`` to ``hi`` (no upper bound: a positive integer)."""

    def __init__(self, default: Any = Field.REQUIRED, *, lo: int = 1, hi: int | None = None):
        super().__init__(default)
        self.lo, self.hi = lo, hi

    def parse(self, value, path: str) -> int:
        hi = self.hi if self.hi is not None else MAX_INTEGER
        if (isinstance(value, bool) or not isinstance(value, int) or value < self.lo
                or value > hi):
            what = (f"an integer from {self.lo} to {self.hi}" if self.hi is not None
                    else f"a positive integer (at most {MAX_INTEGER:.0e})")
            shown = (f"an integer of {len(str(value))} digits" if isinstance(value, int)
                     and len(str(value)) > 20 else _show(value))
            raise ConfigError(path, f"must be {what} (got {shown})")
        return int(value)


class Boolean(Field):
    def parse(self, value, path: str) -> bool:
        return _boolean(value, path)


class Choice(Field):
    """One of ``choices`` (an unknown one gets the closest suggestion)."""

    def __init__(self, choices, default: Any = Field.REQUIRED):
        super().__init__(default)
        self.choices = tuple(choices)

    def parse(self, value, path: str):
        if not _known(value, self.choices):
            raise ConfigError(path, _choice_message(value, self.choices))
        return value


class Text(Field):
    """Non-empty text; ``what`` describes a valid value for the error line."""

    def __init__(self, default: Any = Field.REQUIRED, *, what: str = "text"):
        super().__init__(default)
        self.what = what

    def parse(self, value, path: str) -> str:
        if not isinstance(value, str) or not value:
            raise ConfigError(path, f"must be {self.what} (got {_show(value)})")
        return value


def section(node, path: str, fields: Mapping[str, Field]) -> dict[str, Any]:
    """The mapping at ``path`` read with ``fields``: unknown keys named with the closest
    valid one, each value parsed, defaults filled in, a missing required key named."""
    node = _mapping(node if node is not None else {}, path)
    _check_keys(node, tuple(fields), path)
    out = {}
    for key, f in fields.items():
        where = f"{path}.{key}" if path else key
        if key in node:
            out[key] = f.parse(node[key], where)
        elif f.default is Field.REQUIRED:
            raise ConfigError(where, f"missing ({f.missing})" if f.missing else "missing")
        else:
            out[key] = f.default
    return out


def _param_value(name: str, value, path: str) -> float:
    v = _number(value, path)
    if name in POSITIVE and v <= 0:
        raise ConfigError(path, f"must be positive (got {v:g})")
    return v


def _axis(node, path: str, names, listed: bool = False,
          max_num: int = MAX_AXIS_POINTS) -> Axis:
    """An axis ``{name, start, stop, num}``, or with ``listed`` also ``{name, values}``."""
    node = _mapping(node, path)
    keys = AXIS_KEYS + (("values",) if listed else ())
    _check_keys(node, keys, path)
    if "name" not in node:
        raise ConfigError(f"{path}.name", "missing (the parameter to sweep)")
    name = node["name"]
    if not _known(name, names):
        raise ConfigError(f"{path}.name", _choice_message(name, names))
    if listed and "values" in node:
        vals = node["values"]
        if not isinstance(vals, list) or not vals:
            raise ConfigError(f"{path}.values", "must be a non-empty list of numbers")
        if len(vals) > max_num:
            raise ConfigError(f"{path}.values", f"must have at most {max_num} values (got "
                                                f"{len(vals)})")
        values = tuple(_param_value(name, v, f"{path}.values[{i}]") for i, v in enumerate(vals))
        return Axis(str(name), values[0], values[-1], len(values), values)
    for key in AXIS_KEYS[1:]:
        if key not in node:
            raise ConfigError(f"{path}.{key}", "missing (give values, or start, stop, num)"
                              if listed else "missing (an axis needs name, start, stop, num)")
    start = _param_value(name, node["start"], f"{path}.start")
    stop = _number(node["stop"], f"{path}.stop")
    if stop <= start:
        raise ConfigError(f"{path}.stop", f"must be greater than start ({start:g}) (got {stop:g})")
    num = node["num"]
    if isinstance(num, bool) or not isinstance(num, int) or num < 1:
        raise ConfigError(f"{path}.num", f"must be a positive integer (got {_show(num)})")
    if num < 2:
        raise ConfigError(f"{path}.num", f"must be at least 2 to span start..stop (got {num})")
    if num > max_num:
        raise ConfigError(f"{path}.num", f"must be at most {max_num} (got {num})")
    return Axis(str(name), start, stop, int(num))


def _choice_message(value, choices) -> str:
    return f"must be one of {', '.join(choices)} (got {_show(value)}){_hint(value, choices)}"


def _acceleration_gain(model, form: str, values: Mapping[str, float]) -> float | None:
    """The dimensionless acceleration gain A of fully fixed values, if known."""
    if form == "physical":
        A = model.acceleration_gain(values)
        return None if A is None else float(A)
    name = forms.gains(model, form)[2]
    return values.get(name)


def _panels(node, path: str, names, used) -> tuple[tuple[dict[str, float], ...], tuple[str, ...]]:
    """Panels as a mapping {name, values} or a list of mappings (with optional label)."""
    if node is None:
        return ({},), ("",)
    if isinstance(node, Mapping):
        _check_keys(node, ("name", "values"), path)
        if "name" not in node or "values" not in node:
            raise ConfigError(path, "give name and values, or a list of mappings (one per panel)")
        name = node["name"]
        values = node["values"]
        if not isinstance(name, str):
            raise ConfigError(f"{path}.name", _choice_message(name, names))
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{path}.values", "must be a non-empty list of numbers")
        node = [{name: v} for v in values]
        entry_path = f"{path}.values"
    elif not isinstance(node, list) or not node:
        raise ConfigError(path, "must be a mapping {name, values} or a non-empty list of mappings")
    else:
        entry_path = path
    if len(node) > MAX_WINDOWS:
        raise ConfigError(path, f"must have at most {MAX_WINDOWS} panels (got {len(node)})")
    panels = []
    keys = None
    labels = []
    for i, entry in enumerate(node):
        p = f"{entry_path}[{i}]"
        entry = dict(_mapping(entry, p))
        label = entry.pop("label", None)
        if label is not None and not isinstance(label, str):
            raise ConfigError(f"{p}.label", f"must be text (got {_show(label)})")
        labels.append(label or "")
        if keys is None:
            keys = tuple(entry)
        elif tuple(entry) != keys:
            raise ConfigError(p, f"every panel must set the same parameters ({', '.join(keys)})")
        panel = {}
        for k, v in entry.items():
            key = f"{p}.{k}" if entry_path == path else p  # shorthand lists name no keys
            if not _known(k, names):
                raise ConfigError(key, _choice_message(k, names))
            if k in used:
                raise ConfigError(key, f"'{k}' is already swept on the chart axis {used[k]}")
            panel[str(k)] = _param_value(k, v, key)
        panels.append(panel)
    return tuple(panels), tuple(labels)


PLOT_FIELDS = {"style": Choice(PLOT_STYLES, "decay"), "counts": Boolean(False),
               "columns": Integer(3), "views": Choice(("all", "zoom"), "all"),
               "omega": Boolean(False)}


def _plot(node, path: str) -> PlotSpec:
    return PlotSpec(**section(node, path, PLOT_FIELDS))


def chart_spec(raw: Any) -> ChartSpec:
    """Validate a parsed YAML document and resolve it into a :class:`ChartSpec`."""
    raw = _mapping(raw if raw is not None else {}, "config")
    _check_keys(raw, TOP_KEYS, "")
    model = model_of(raw, "chart")
    controller = controller_of(raw, model, "chart")
    valid_forms = model.parameter_forms
    form = raw.get("form", valid_forms[0] if len(valid_forms) == 1 else None)
    if form is None:
        raise ConfigError("form", f"missing (one of {', '.join(valid_forms)})")
    if not _known(form, valid_forms):
        raise ConfigError("form", _choice_message(form, valid_forms) + (
            f" (the {model.name} model has no reduced forms)" if _known(form, forms.FORM_NAMES)
            else ""))
    names = tuple(n for n in forms.parameters(model, form)
                  if n not in ("alpha", *model.limits))
    title = title_of(raw)

    fixed: dict[str, float] = dict(model.chart_defaults if form == "physical"
                                   else forms.REDUCED_DEFAULTS[form])
    preset = raw.get("preset")
    if preset is not None:
        if not _known(preset, model.presets):
            raise ConfigError("preset", _choice_message(preset, model.presets))
        fixed.update(forms.form_values_from_physical(
            model, form, models.physical_from_preset(preset, model)))
    params = _mapping(raw.get("parameters", {}) or {}, "parameters")
    given = given_parameters(model, params, names, "parameters")
    fixed = model.merge(fixed, given) if form == "physical" else {**fixed, **given}
    unswept = dict(fixed)  # before the axes and panels take their parameters

    chart = _mapping(raw.get("chart"), "chart") if "chart" in raw else None
    if chart is None:
        raise ConfigError("chart", "missing (give at least chart.x and chart.y)")
    _check_keys(chart, CHART_KEYS, "chart")
    for key in ("x", "y"):
        if key not in chart:
            raise ConfigError(f"chart.{key}", "missing (an axis: {name, start, stop, num})")
    x = _axis(chart["x"], "chart.x", names)
    y = _axis(chart["y"], "chart.y", names)
    if x.name == y.name:
        raise ConfigError("chart.y.name", f"must differ from chart.x.name (both '{x.name}')")
    used = {x.name: "chart.x", y.name: "chart.y"}
    panels, panel_labels = _panels(chart.get("panels"), "chart.panels", names, used)
    for name in used:
        fixed.pop(name, None)
    for name in panels[0]:
        fixed.pop(name, None)

    have = set(fixed) | set(used) | set(panels[0])
    missing = (model.missing(have, model.chart_required) if form == "physical" else
               [f"'{n}'" for n in forms.REDUCED_REQUIRED[form] if n not in have])
    if missing:
        raise ConfigError("parameters", f"missing a value for {missing[0]}, needed by form "
                                        f"{form}: set it here, on a chart axis, or per panel")
    with evaluating("parameters"):
        problem = model.check({**unswept, **panels[0]}) if form == "physical" else None
        if problem is not None:
            raise ConfigError(key_of("parameters", problem[0]), problem[1])
        _check_acceleration(model, form, fixed, panels, used, unswept)

    markers = _markers(chart.get("markers", []), "chart.markers", x, y)
    dcurves = _boolean(chart.get("dcurves", False), "chart.dcurves")
    taylor = _boolean(chart.get("taylor", False), "chart.taylor")
    gains = set(forms.gains(model, form)[:2])
    if (dcurves or taylor) and not model.scalar:
        raise ConfigError("chart.dcurves" if dcurves else "chart.taylor",
                          f"is drawn for the scalar equation only; the {model.name} model's "
                          f"chart shows its unstable-root counts instead (plot.counts: true)")
    if (dcurves or taylor) and {x.name, y.name} != gains:
        key = "chart.dcurves" if dcurves else "chart.taylor"
        raise ConfigError(key, f"needs the axes to be the gains {' and '.join(sorted(gains))} "
                               f"(got {x.name}, {y.name})")
    if taylor:
        ka_name = forms.gains(model, form)[2]
        if all(pv.get(ka_name, fixed.get(ka_name, 0.0)) != 0 for pv in panels):
            raise ConfigError("chart.taylor", f"is the PD approximation: needs {ka_name} = 0 "
                                              "in at least one panel")
    zoom, zoom_panels = _zoom(chart.get("zoom", []), "chart.zoom", x, y, len(panels))
    return ChartSpec(title=title, model=model.name, controller=controller, form=form, fixed=fixed,
                     x=x, y=y, panels=panels,
                     markers=markers, dcurves=dcurves, taylor=taylor,
                     plot=_plot(raw.get("plot"), "plot"), preset=preset,
                     zoom=zoom, zoom_panels=zoom_panels, panel_labels=panel_labels)


def _zoom(node, path: str, x: Axis, y: Axis, n_panels: int):
    """Zoom windows, each computed on its own grid of x.num by y.num: a list of
    ``[x0, x1, y0, y1]`` (a window on every panel) or ``{window: [x0, x1, y0, y1],
    panel: i}`` (a window on panel i alone). Returns the windows and, per window, the
    panels it covers (empty: all)."""
    if not isinstance(node, list):
        raise ConfigError(path, "must be a list of [x0, x1, y0, y1] windows")
    if len(node) > MAX_WINDOWS:
        raise ConfigError(path, f"must have at most {MAX_WINDOWS} windows (got {len(node)})")
    windows, panels = [], []
    for i, z in enumerate(node):
        zp = f"{path}[{i}]"
        covers: tuple[int, ...] = ()
        if isinstance(z, Mapping):
            _check_keys(z, ("window", "panel"), zp)
            if "window" not in z:
                raise ConfigError(f"{zp}.window", "missing ([x0, x1, y0, y1])")
            if "panel" in z:
                covers = (Integer(lo=0, hi=n_panels - 1).parse(z["panel"], f"{zp}.panel"),)
            zp, z = f"{zp}.window", z["window"]
        if not isinstance(z, list) or len(z) != 4:
            raise ConfigError(zp, f"must be a list [x0, x1, y0, y1] (got {_show(z)})")
        x0, x1, y0, y1 = (_number(v, zp) for v in z)
        if x1 <= x0 or y1 <= y0:
            raise ConfigError(zp, f"needs x0 < x1 and y0 < y1 (got {z})")
        for name, lo in ((x.name, x0), (y.name, y0)):
            if name in POSITIVE and lo <= 0:
                raise ConfigError(zp, f"{name} must be positive (got {lo:g})")
        windows.append((x0, x1, y0, y1))
        panels.append(covers)
    return tuple(windows), tuple(panels)


def _check_acceleration(model, form, fixed, panels, used, unswept) -> None:
    """A chart needs |A| < 1 wherever A is fixed: |A| > 1 has infinitely many unstable
    roots (2013 section 4.3) and |A| = 1 is degenerate, so such a panel shows nothing.
    An axis may still cross |A| = 1; those points are flagged in the output. The error
    names the panel only if the fixed parameters alone (``unswept``) pass."""
    ka_name = forms.gains(model, form)[2]
    if any(model.stem(n) == ka_name for n in used):
        return
    label = model.acceleration_gain_text() if form == "physical" else ka_name
    for i, panel in enumerate(panels):
        A = _acceleration_gain(model, form, {**fixed, **panel})
        if A is None or abs(A) < 1:
            continue
        try:
            alone = _acceleration_gain(model, form, unswept)
        except KeyError:  # a parameter given per panel only
            alone = None
        scales_A = form == "physical" and set(panel) & set(model.acceleration_gain_depends)
        mine = [n for n in panel if model.stem(n) == ka_name]  # Ka, or its entries
        if (alone is not None and abs(alone) >= 1) or not (mine or scales_A):
            key = f"parameters.{ka_name}"
        else:
            key = f"chart.panels[{i}]" + (f".{mine[0]}" if mine else "")
        raise ConfigError(key, f"{label} must satisfy |{label}| < 1 for a chart: |{label}| > 1 "
                               f"has infinitely many unstable roots and |{label}| = 1 is "
                               f"degenerate (got {A:g})")


def _markers(node, path: str, x: Axis, y: Axis) -> tuple[Marker, ...]:
    if not isinstance(node, list):
        raise ConfigError(path, "must be a list of {label, <x>, <y>} mappings")
    out = []
    for i, m in enumerate(node):
        p = f"{path}[{i}]"
        m = _mapping(m, p)
        _check_keys(m, ("label", x.name, y.name), p)
        for key in ("label", x.name, y.name):
            if key not in m:
                raise ConfigError(f"{p}.{key}", "missing")
        label = m["label"]
        if not isinstance(label, str | int | float):
            raise ConfigError(f"{p}.label", f"must be text (got {_show(label)})")
        out.append(Marker(str(label), _number(m[x.name], f"{p}.{x.name}"),
                          _number(m[y.name], f"{p}.{y.name}")))
    return tuple(out)


RUNNER_FIELDS = {"scheduler": Text(None, what="an address such as tcp://HOST:8786 or local:4"),
                 "timeout": Number(None, positive=True, units="s"), "jobs": Integer(None)}


def runner_section(doc: Mapping) -> dict:
    """The optional ``runner:`` section of a parsed config: scheduler address, timeout
    [s], jobs (those given). The command line's --scheduler, --scheduler-timeout and -j
    take precedence."""
    opts = section(doc.get("runner"), "runner", RUNNER_FIELDS)
    return {k: v for k, v in opts.items() if v is not None}


def parse_override(text: str) -> tuple[list[str], Any]:
    """``chart.x.num=101`` -> (["chart", "x", "num"], 101); the value is read as YAML."""
    if "=" not in text:
        raise ConfigError("--set", f"expected KEY.PATH=VALUE (got {text!r})")
    key, value = text.split("=", 1)
    parts = key.strip().split(".")
    if not all(parts):
        raise ConfigError("--set", f"expected KEY.PATH=VALUE (got {text!r})")
    try:
        parsed = yamlio.parse(value)
    except yaml.YAMLError:
        parsed = value
    except yamlio.YAMLProblem as exc:
        where = ".".join(parts) + (f".{exc.path}" if exc.path else "")
        raise ConfigError(f"--set {where}", exc.message) from None
    return parts, parsed


def apply_overrides(raw: Any, overrides: list[str]) -> Any:
    """Apply ``--set key.path=value`` overrides to a parsed config (a deep copy)."""
    import copy

    raw = copy.deepcopy(raw) if raw is not None else {}
    for text in overrides:
        parts, value = parse_override(text)
        node = raw
        for i, part in enumerate(parts[:-1]):
            if isinstance(node, list):
                raise ConfigError(".".join(parts[:i + 1]), "cannot override inside a list")
            nxt = node.get(part)
            if nxt is None:
                nxt = node[part] = {}
            if not isinstance(nxt, dict):
                raise ConfigError(".".join(parts[:i + 1]),
                                  "is not a mapping; cannot set a key in it")
            node = nxt
        node[parts[-1]] = value
    return raw


def read_yaml(path: str | os.PathLike) -> tuple[str, Any]:
    """Read a config file: its text and the parsed document, with readable errors."""
    p = Path(path)
    if not p.exists():
        raise ConfigError("", f"config file not found: {p}")
    if p.is_dir():
        raise ConfigError("", f"config path is a directory, not a file: {p}")
    if not p.is_file():  # a FIFO or a device would block or never end
        raise ConfigError("", f"config path is not a regular file: {p}")
    if p.stat().st_size > MAX_CONFIG_BYTES:
        raise ConfigError("", f"config file {p} is larger than {MAX_CONFIG_BYTES // 2**20} MiB; "
                              f"a config is a few kB")
    try:
        text = p.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError("", f"cannot read config file {p}: {exc}") from None
    if not text.strip():
        raise ConfigError("", f"config file is empty: {p}")
    try:
        doc = yamlio.parse(text)
    except yamlio.YAMLProblem as exc:
        raise ConfigError(exc.path, exc.message) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError("", f"invalid YAML in {p}{where}: {problem}") from None
    if not isinstance(doc, Mapping):
        raise ConfigError("", f"config file {p} must hold a mapping of keys (got {_show(doc)})")
    return text, doc


def load_chart(path: str | os.PathLike,
               overrides: list[str] | None = None) -> tuple[str, ChartSpec]:
    """Read, override and validate a chart config: (its text, the resolved spec)."""
    text, doc = read_yaml(path)
    return text, chart_spec(apply_overrides(doc, overrides or []))


def default_output(config_path: str | os.PathLike) -> Path:
    """``configs/<paper>/<fig>.yaml`` -> ``outputs/<paper>/<fig>.h5``: the folder that
    holds ``configs/`` gets an ``outputs/`` mirroring it, wherever the command runs (from
    inside ``configs/`` too). A config elsewhere mirrors its path below the working
    directory (``a/b.yaml`` -> ``outputs/a/b.h5``), or its folder's name if outside it.
    Returned relative to the working directory where that is possible."""
    p = Path(config_path).resolve()  # no '..' may lead the output out of outputs/
    parts = p.with_suffix(".h5").parts
    cwd = Path.cwd().resolve()
    if "configs" in parts:
        i = len(parts) - 1 - parts[::-1].index("configs")
        out = Path(*parts[:i], "outputs", *parts[i + 1:])
    elif p.is_relative_to(cwd):
        out = cwd / "outputs" / p.with_suffix(".h5").relative_to(cwd)
    else:
        out = cwd / "outputs" / p.parent.name / p.with_suffix(".h5").name
    return out.relative_to(cwd) if out.is_relative_to(cwd) else out
