"""quasistatic: quasi-static force models and optimal wheel torques for passively suspended
wheeled robots, from Python at Rust speed.

>>> import quasistatic as qs
>>> p = qs.Pipeline.load("models/shrimp.ron")
>>> s = p.state("step_front", set={"pitch": 0.06})
>>> r = p.optimize(s, chain="exact")
>>> r.status, round(r.max_ratio, 4)            # doctest: +SKIP
('solved', 0.3312)

Every call that computes releases the GIL; ``Pipeline.optimize_batch`` runs many states on
all cores. Tables (``traverse``, ``climb``, ``sweep``) are pandas DataFrames when pandas is
installed and dicts of NumPy arrays otherwise. Errors are ``QuasistaticError`` subclasses with
the located message and ``file``, ``line``, ``column``, ``hint`` attributes.
"""

from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

from . import _native
from ._native import (
    ChainError,
    ModelError,
    OptimizeResult,
    PlacementError,
    QuasistaticError,
    State,
    TerrainError,
)
from ._sweep import sweep
from ._tables import table

__all__ = [
    "Pipeline",
    "State",
    "OptimizeResult",
    "QuasistaticError",
    "ModelError",
    "TerrainError",
    "ChainError",
    "PlacementError",
    "sweep",
    "import_model",
]

_STRATEGIES = ["equal_torques", "paper", "exact"]


def import_model(
    path: str,
    format: Optional[str] = None,
    *,
    root: Optional[str] = None,
    wheels: Optional[Sequence[str]] = None,
    passive: Optional[Sequence[str]] = None,
    lock: Optional[Sequence[str]] = None,
    differential: Optional[Sequence[Tuple[str, str]]] = None,
    args: Optional[Mapping[str, str]] = None,
    packages: Optional[Mapping[str, str]] = None,
    masses: Optional[Mapping[str, float]] = None,
    radius: Optional[float] = None,
) -> Dict[str, Any]:
    """Imports a URDF, xacro, SDF or MJCF description, as ``quasistatic import`` does.

    Returns ``{"text": ..., "diagnosis": ...}``: the RON model (give it to
    :meth:`Pipeline.from_str`, or write it to a file) and what the importer found (the
    mobility, every joint's role, what is wrong with the description as a mechanism). Joint
    lists take globs (``"joint_STR_*"``); ``packages`` resolves ``$(find pkg)``. A bad file
    raises :class:`ModelError` with its file, line and column.
    """
    return _native.import_model(
        str(path),
        format,
        root,
        list(wheels) if wheels else None,
        list(passive) if passive else None,
        list(lock) if lock else None,
        [tuple(p) for p in differential] if differential else None,
        dict(args) if args else None,
        {k: str(v) for k, v in packages.items()} if packages else None,
        dict(masses) if masses else None,
        radius,
    )


class Pipeline:
    """A model and its once-per-model structure (the reduction plan).

    Build it once per model with :meth:`load` or :meth:`from_str`; every method then takes a
    :class:`State` and only feeds numbers through the plan.
    """

    __slots__ = ("_native",)

    def __init__(self, native: "_native.Pipeline") -> None:
        self._native = native

    @staticmethod
    def load(path: Union[str, "os.PathLike[str]"], params: Optional[Mapping[str, float]] = None) -> "Pipeline":
        """Loads a model file; ``params`` overrides parameters of the file (a design variant)."""
        return Pipeline(_native.Pipeline.load(path, dict(params) if params else None))

    @staticmethod
    def from_str(text: str, params: Optional[Mapping[str, float]] = None, file: str = "<string>") -> "Pipeline":
        """Parses a model given as RON text; ``file`` names it in error messages."""
        return Pipeline(_native.Pipeline.from_str(text, dict(params) if params else None, file))

    @property
    def name(self) -> str:
        """The model's name."""
        return self._native.name

    @property
    def states(self) -> List[str]:
        """The model's named states."""
        return self._native.states

    @property
    def variables(self) -> List[str]:
        """The model's state variables, in order."""
        return self._native.variables

    def state(self, name: Optional[str] = None, set: Optional[Mapping[str, float]] = None) -> State:
        """The named state (or the defaults), with the variables in ``set`` changed and the
        kinematic loops closed."""
        return self._native.state(name, dict(set) if set else None)

    def mobility(self, state: State) -> Dict[str, Any]:
        """Grübler's count (``grubler``) and the rank analysis (``rank``) at ``state``."""
        return self._native.mobility(state)

    def reduce(self, state: State) -> Dict[str, Any]:
        """The reduced system ``M U = R`` at ``state``: ``M`` (rows x cols) and ``R`` as NumPy
        arrays, ``unknowns`` (per column ``name``, ``part``, ``joint``, ``kind``), ``rows``,
        ``cols``, ``rank``, ``solution_dim``, ``consistent``, ``free`` and ``affine``."""
        return self._native.reduce(state)

    def optimize(self, state: State, chain: str = "paper", measure: Optional[str] = None) -> OptimizeResult:
        """Optimal wheel torques at ``state``.

        ``chain`` is ``"paper"``, ``"exact"``, ``"equal_torques"`` or the path of a chain file;
        ``measure`` is ``"paper"`` (``|T|/N``) or ``"cone"`` (the friction-cone ratio), default
        the chain's. The result has ``status``, ``max_ratio`` (None unless solved),
        ``torques`` and ``contacts`` (dicts by name), ``stages``, ``reference``,
        ``verification``.
        """
        return self._native.optimize(state, chain, measure)

    def optimize_batch(self, states: Sequence[State], chain: str = "paper", measure: Optional[str] = None,
                       threads: Optional[int] = None) -> List[OptimizeResult]:
        """:meth:`optimize` over many states in parallel, with the GIL released: on all cores,
        or on ``threads`` threads (1: in order on one); the results keep the order of
        ``states``. ``threads=0`` raises ValueError."""
        return self._native.optimize_batch(list(states), chain, measure, threads)

    def bench(self, state: State, chain: str = "paper", repeat: int = 1000,
              measure: Optional[str] = None) -> Dict[str, Any]:
        """Median microseconds per state of the reduction and of ``chain`` on one core,
        ``repeat`` runs each, timed in Rust as ``quasistatic bench`` times them (to size the
        controller of a rover): ``reduce_us``, ``optimize_us``, ``repeat``, ``status`` and
        ``max_ratio`` (None unless solved). The chain runs without the certified reference
        beside it."""
        return self._native.bench(state, chain, repeat, measure)

    def place(self, terrain: str, at: float = 0.0, y: float = 0.0, heading: float = 0.0,
              chains: Sequence[str] = _STRATEGIES) -> Dict[str, Any]:
        """The rover placed on ``terrain`` (a shorthand such as ``"step:at=0.5,height=0.1"`` or
        a terrain file) at station ``at``: the position report of ``quasistatic place --json``."""
        return self._native.place(terrain, at, y, heading, list(chains))

    def to_mjcf(self, state: Optional[State] = None, terrain: Optional[str] = None, at: float = 0.0,
                y: float = 0.0, heading: float = 0.0, chain: str = "exact", mu: float = 1.0,
                climbing: bool = False) -> str:
        """The MJCF text (a MuJoCo model) of the rover in its pose, as ``quasistatic export``:
        placed on ``terrain`` at station ``at``, or without a terrain ``state`` (default: the
        model's defaults) on the plane through its contact points. The torques of ``chain``
        are the controls of the keyframe ``qs_pose``; ``mu`` is the wheels' friction. With
        ``climbing``, where a wheel is in a step's corner, the torques that climb it (the
        ground contact released) instead of those that hold the rover still on both points."""
        return self._native.to_mjcf(state, terrain, at, y, heading, chain, mu, climbing)

    def traverse(self, terrain: str, start: float, stop: float, step: float, y: float = 0.0,
                 heading: float = 0.0, chains: Sequence[str] = _STRATEGIES):
        """A traversal of ``terrain`` from ``start`` to ``stop`` every ``step`` metres, the
        positions just after contact events added: one row per position with the columns of
        ``quasistatic traverse --csv``. With pandas, a DataFrame whose ``attrs["summary"]``
        holds the required friction per strategy and the count per status."""
        columns, summary = self._native.traverse(terrain, start, stop, step, y, heading, list(chains))
        return table(columns, {"summary": summary})

    def climb(self, obstacle: str = "step", heights: str = "0.5r:4r:0.5r",
              mus: Sequence[float] = (0.5, 0.8, 1.0), chains: Sequence[str] = _STRATEGIES,
              spacing: Optional[float] = None, refine: int = 4, run: float = 0.3, count: int = 3):
        """The climbing envelope: one row per height and strategy (``height``, ``h_over_r``,
        ``strategy``, ``required_mu``, ``failure``, as ``quasistatic climb --csv``). With
        pandas, ``attrs["h_max"]`` maps each friction coefficient to the largest height per
        strategy. ``heights`` is ``H0:H1:DH`` in metres or wheel radii (``0.5r``)."""
        columns, h_max = self._native.climb(obstacle, heights, list(mus), list(chains), spacing, refine, run, count)
        return table(columns, {"h_max": h_max})

    def __repr__(self) -> str:
        return f"Pipeline({self.name!r})"
