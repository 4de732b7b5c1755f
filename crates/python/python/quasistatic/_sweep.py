"""Design sweeps: a grid over model parameters, one metric per design (and per state for the
``optimize`` metric), run here on all cores or on Dask (``quasistatic.dask``) with the same
rows. The metrics are the library's (``quasistatic_capability::sweep``), as the command
line's ``sweep``."""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from . import _native
from ._tables import table

METRICS = ("optimize", "climb", "gradeability", "traverse")
_BUILTIN_CHAINS = ("equal_torques", "paper", "exact")


def _chain_spec(name: str) -> Tuple[str, Optional[str]]:
    """A chain by name, or a chain file with its text (read here, so that remote workers need
    not see the file)."""
    if name in _BUILTIN_CHAINS:
        return (name, None)
    try:
        with open(name, encoding="utf-8") as f:
            return (name, f.read())
    except OSError as e:
        raise _native.ChainError(
            f"cannot read chain file {name}: {e}\nhelp: give `equal_torques`, `paper`, `exact` or the path of a chain file"
        ) from None


def _names(chains: Union[str, Sequence[str]]) -> List[str]:
    if isinstance(chains, str):
        return [c.strip() for c in chains.split(",") if c.strip()]
    return list(chains)


@dataclass
class Job:
    """A prepared sweep: the model text, the grid and the metric's settings."""

    text: str
    file: str
    names: List[str]
    designs: List[List[float]]
    metric: str
    options: Dict[str, Any] = field(default_factory=dict)

    def run(self, designs: Sequence[Sequence[float]], offset: int = 0, parallel: bool = True,
            text: Optional[str] = None) -> List[Dict[str, Any]]:
        """The rows of ``designs`` (indices from ``offset``)."""
        return _native.evaluate_designs(
            self.text if text is None else text, self.file, self.names,
            [list(d) for d in designs], self.metric, offset=offset, parallel=parallel,
            **self.options,
        )

    def frame(self, rows: List[Dict[str, Any]]):
        """One table of the rows of every design, in grid order: a column per parameter,
        ``state`` (the ``optimize`` metric only), then the metric's columns, sorted by name."""
        return self.frame_columns([columns_of(rows)])

    def frame_columns(self, parts: Sequence[Dict[str, list]]):
        """:meth:`frame` of rows given as columns (:func:`columns_of`), part by part (the
        chunks of a Dask sweep, each its own columns): the parts are joined column by
        column, with no loop over rows in Python."""
        keys = sorted({k for part in parts for k in part if k not in ("design", "state")})
        nan = float("nan")

        def joined(key: str) -> list:
            out: list = []
            for part in parts:
                if key in part:
                    out.extend(part[key])
                else:
                    fill = None if key in ("error", "status") else nan
                    out.extend([fill] * len(part["design"]))
            return out

        design = joined("design")
        # Rows come in grid order from a local run and chunk by chunk; sorted (stably, the
        # states of a design keeping their order) only where they do not.
        order = None
        if any(a > b for a, b in zip(design, design[1:])):
            order = sorted(range(len(design)), key=design.__getitem__)
        pick = (lambda v: v) if order is None else (lambda v: [v[i] for i in order])
        design = pick(design)
        columns: Dict[str, list] = {}
        for k, n in enumerate(self.names):
            columns[n] = [self.designs[d][k] for d in design]
        if self.metric == "optimize":
            columns["state"] = pick(joined("state"))
        for c in keys:
            columns[c] = pick(joined(c))
        return table(columns)


def columns_of(rows: Sequence[Dict[str, Any]]) -> Dict[str, list]:
    """Rows as columns: every key any row has, with ``None`` (``error``, ``status``) or NaN
    where a row lacks it."""
    keys = {k for r in rows for k in r}
    nan = float("nan")
    out = {}
    for k in keys:
        fill = None if k in ("error", "status") else nan
        out[k] = [r.get(k, fill) for r in rows]
    out.setdefault("design", [])
    return out


def prepare(model: Union[str, "os.PathLike[str]"], params: Mapping[str, Sequence[float]],
            metric: str = "optimize", states: Optional[Sequence[Optional[str]]] = None,
            chain: str = "exact", measure: Optional[str] = None,
            chains: Union[str, Sequence[str]] = ("equal_torques", "exact"),
            heights: str = "0.5r:4r:0.5r", mus: Sequence[float] = (0.5, 0.8, 1.0),
            terrain: Optional[str] = None, path: Tuple[float, float, float] = (0.0, 1.0, 0.01)) -> Job:
    """Reads the model, builds the grid and checks the first design here, so that a wrong
    model, parameter name or metric is an exception before anything runs."""
    if metric not in METRICS:
        raise ValueError(f"unknown metric `{metric}`\nhelp: give one of {', '.join(METRICS)}")
    if not params:
        raise ValueError("a sweep needs at least one parameter\nhelp: for example params={\"max_trq\": [1.0, 2.0]}")
    file = os.fspath(model)
    try:
        with open(file, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise _native.ModelError(f"cannot read model file {file}: {e}\nhelp: check the path and the file's permissions") from None
    names = list(params)
    axes = []
    for n in names:
        values = params[n]
        values = [float(values)] if isinstance(values, (int, float)) else [float(v) for v in values]
        if not values:
            raise ValueError(f"parameter `{n}` has no values\nhelp: give a list of numbers")
        axes.append(values)
    designs = [list(d) for d in itertools.product(*axes)]
    if metric == "optimize":
        states = [None] if states is None else list(states)
        if not states:
            raise ValueError("the optimize metric needs states\nhelp: for example states=[\"flat\", \"step_front\"]")
    terrain_spec = None
    if terrain is not None:
        text_of = None
        if os.path.isfile(terrain):
            with open(terrain, encoding="utf-8") as f:
                text_of = f.read()
        terrain_spec = (terrain, text_of)
    options: Dict[str, Any] = {
        "states": list(states) if states is not None else [None],
        "chain": _chain_spec(chain),
        "measure": measure,
        "chains": [_chain_spec(c) for c in _names(chains)],
        "heights": heights,
        "mus": [float(m) for m in mus],
        "terrain": terrain_spec,
        "path": tuple(float(x) for x in path),
    }
    # Located errors for the model and the parameter names, once, before the sweep.
    _native.Pipeline.from_str(text, dict(zip(names, designs[0])), file)
    job = Job(text, file, names, designs, metric, options)
    # The metric's own settings (chains, terrain, path) are checked on no design.
    job.run([], parallel=False)
    return job


def sweep(model: Union[str, "os.PathLike[str]"], params: Mapping[str, Sequence[float]],
          metric: str = "optimize", states: Optional[Sequence[Optional[str]]] = None, **options):
    """A sweep over the grid of ``params`` (name -> values; the first outermost) on all cores
    of this machine: one row per design (and per state for ``metric="optimize"``).

    Metrics: ``"optimize"`` (``status``, ``max_ratio``, ``torque_<joint>`` at each of
    ``states`` with ``chain``, default ``"exact"``, and ``measure``), and those of
    ``quasistatic sweep``: ``"climb"`` (``h_max_<chain>_mu<mu>``; ``heights``, ``mus``,
    ``chains``), ``"gradeability"`` (``tip_over_<dir>``, ``<dir>_mu<mu>``; ``mus``,
    ``chains``) and ``"traverse"`` (``required_mu_<chain>``, ``positions_<status>``;
    ``terrain``, ``path=(start, stop, step)``, ``chains``). A design that cannot be evaluated
    has its message in the ``error`` column.
    """
    job = prepare(model, params, metric, states, **options)
    return job.frame(job.run(job.designs, parallel=True))
