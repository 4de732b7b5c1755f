"""Type stubs of the extension module (the Rust side of ``quasistatic``)."""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

class QuasistaticError(Exception):
    """Any error of quasistatic, with where it is and how to fix it."""
    file: Optional[str]
    line: Optional[int]
    column: Optional[int]
    hint: Optional[str]

class ModelError(QuasistaticError):
    """A model file, parameter override or state that is wrong."""

class TerrainError(QuasistaticError):
    """A terrain file or shorthand that is wrong."""

class ChainError(QuasistaticError):
    """An optimiser chain (file or name) that is wrong, or an optimisation that cannot run."""

class PlacementError(QuasistaticError):
    """A rover that cannot be placed on a terrain, or a capability analysis that cannot run."""

class State:
    """A state of a model: one value per state variable, kinematic loops closed."""
    @property
    def name(self) -> Optional[str]:
        """The named state it started from (None for the model's defaults)."""
    @property
    def values(self) -> Dict[str, float]:
        """The values by variable name, in the model's order."""
    def __getitem__(self, name: str) -> float: ...
    def __len__(self) -> int: ...

class OptimizeResult:
    """The optimum of a chain at a state."""
    @property
    def status(self) -> str:
        """``solved``, ``infeasible``, ``failed`` or ``not_converged``."""
    @property
    def max_ratio(self) -> Optional[float]:
        """The slip measure at the optimum; None unless solved."""
    @property
    def torques(self) -> Dict[str, float]:
        """Torque per motor joint (N m)."""
    @property
    def contacts(self) -> Dict[str, Dict[str, Any]]:
        """Per wheel part: ``contact``, ``normal``, ``tangential``, ``ratio`` (and ``lateral``,
        ``cone_ratio``, ``rolling_coefficient`` where they apply)."""
    @property
    def stages(self) -> List[Dict[str, Any]]:
        """Per stage: ``name``, ``status``, ``objective``, ``iterations``, ``micros``."""
    @property
    def reference(self) -> Optional[Dict[str, Any]]:
        """Bounds on the optimum: ``lower``, ``upper``, ``certified``, ``note``."""
    @property
    def point(self) -> str:
        """``solution``, ``least_violation`` or ``best_invalid``."""
    @property
    def verification(self) -> Optional[Dict[str, Any]]:
        """The re-check of a solution against the full model."""
    @property
    def infeasibility(self) -> Optional[Dict[str, Any]]:
        """Why it is infeasible or failed."""
    @property
    def warnings(self) -> List[str]:
        """The library's warnings about this run."""
    @property
    def unknowns(self) -> List[float]:
        """The unknowns of interest ``U`` in the reduced system's order."""

class Pipeline:
    """A model with its reduction plan (use ``quasistatic.Pipeline``)."""
    @staticmethod
    def load(path: Union[str, PathLike[str]], params: Optional[Dict[str, float]] = None) -> Pipeline: ...
    @staticmethod
    def from_str(text: str, params: Optional[Dict[str, float]] = None, file: str = "<string>") -> Pipeline: ...
    @property
    def name(self) -> str: ...
    @property
    def states(self) -> List[str]: ...
    @property
    def variables(self) -> List[str]: ...
    def state(self, name: Optional[str] = None, set: Optional[Dict[str, float]] = None) -> State: ...
    def mobility(self, state: State) -> Dict[str, Any]: ...
    def reduce(self, state: State) -> Dict[str, Any]: ...
    def optimize(self, state: State, chain: str = "paper", measure: Optional[str] = None) -> OptimizeResult: ...
    def optimize_batch(self, states: Sequence[State], chain: str = "paper", measure: Optional[str] = None, threads: Optional[int] = None) -> List[OptimizeResult]: ...
    def bench(self, state: State, chain: str = "paper", repeat: int = 1000, measure: Optional[str] = None) -> Dict[str, Any]: ...
    def place(self, terrain: str, at: float = 0.0, y: float = 0.0, heading: float = 0.0, chains: List[str] = ...) -> Dict[str, Any]: ...
    def to_mjcf(self, state: Optional[State] = None, terrain: Optional[str] = None, at: float = 0.0, y: float = 0.0, heading: float = 0.0, chain: str = "exact", mu: float = 1.0, climbing: bool = False) -> str: ...
    def traverse(self, terrain: str, start: float, stop: float, step: float, y: float = 0.0, heading: float = 0.0, chains: List[str] = ...) -> Tuple[Dict[str, list], Dict[str, Any]]: ...
    def climb(self, obstacle: str = "step", heights: str = "0.5r:4r:0.5r", mus: List[float] = ..., chains: List[str] = ..., spacing: Optional[float] = None, refine: int = 4, run: float = 0.3, count: int = 3) -> Tuple[Dict[str, list], Dict[str, Dict[str, float]]]: ...

def evaluate_designs(
    text: str,
    file: str,
    names: List[str],
    designs: List[List[float]],
    metric: str,
    *,
    offset: int = 0,
    states: List[Optional[str]] = ...,
    chain: Tuple[str, Optional[str]] = ...,
    measure: Optional[str] = None,
    chains: List[Tuple[str, Optional[str]]] = ...,
    heights: str = "0.5r:4r:0.5r",
    mus: List[float] = ...,
    terrain: Optional[Tuple[str, Optional[str]]] = None,
    path: Tuple[float, float, float] = (0.0, 1.0, 0.01),
    parallel: bool = True,
) -> List[Dict[str, Any]]:
    """The rows of a chunk of designs: ``design``, ``state`` and the metric's columns."""

def import_model(
    path: str,
    format: Optional[str] = None,
    root: Optional[str] = None,
    wheels: Optional[List[str]] = None,
    passive: Optional[List[str]] = None,
    lock: Optional[List[str]] = None,
    differential: Optional[List[Tuple[str, str]]] = None,
    args: Optional[Dict[str, str]] = None,
    packages: Optional[Dict[str, str]] = None,
    masses: Optional[Dict[str, float]] = None,
    radius: Optional[float] = None,
) -> Dict[str, Any]:
    """A robot description as a model's text and its diagnosis (see ``quasistatic.import_model``)."""
