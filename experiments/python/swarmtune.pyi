# Type stubs for the compiled module `swarmtune` (experiments/python/module.cpp), installed beside
# it. tests/python/module_test.py checks that every function the module has is declared here with
# the same parameter names (a class: its constructor's and methods'), and nothing else.
import os
from typing import Any, Callable, Literal, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy
import numpy.typing

__version__: str

# Numbers may be numpy's: any integer or floating scalar, or an array of shape () holding one
# (typed here as numpy.ndarray); never a bool. A sequence of numbers may be a 1-d numpy array.
Int = Union[int, numpy.integer[Any], numpy.ndarray]
Number = Union[int, float, numpy.integer[Any], numpy.floating[Any], numpy.ndarray]
Numbers = Union[Sequence[Number], numpy.typing.NDArray[Any]]
Params = dict[str, Number]
Path = Union[str, os.PathLike[str]]

class VariantInfo(TypedDict):
    name: str
    trials: int

class ProtocolInfo(TypedDict):
    name: str
    total_trials: int
    common_random_numbers: bool
    variants: list[VariantInfo]

class GeneBounds(TypedDict):
    theta: Tuple[float, float]
    log10_rho: Tuple[float, float]

class RepeatSeeds(TypedDict):
    training: int
    start: int
    optimiser: int

class Wilcoxon(TypedDict):
    n: int
    zeros: int
    w_plus: float
    w_minus: float
    w: float
    p: float
    method: str

def evaluate(params: Params, *, trials: Optional[Int] = None, seed: Int = 1, threads: Int = 0,
             protocol: Optional[Path] = None, protocol_toml: Optional[str] = None, engine: str = "robot",
             round: Int = 0, stream: str = "trial") -> dict[str, Any]:
    """The paper's fitness of one genotype; the dict `swarmtune evaluate --json` prints."""

def evaluate_json(params: Params, *, trials: Optional[Int] = None, seed: Int = 1, threads: Int = 0,
                  protocol: Optional[Path] = None, protocol_toml: Optional[str] = None, engine: str = "robot",
                  round: Int = 0, stream: str = "trial") -> str:
    """evaluate(), as the exact JSON text `swarmtune evaluate --json` prints."""

def simulate(params: Optional[Params] = None, *, scenario: Optional[Path] = None, seed: Int = 1,
             robots: Optional[Int] = None, duration: Optional[Number] = None) -> numpy.typing.NDArray[numpy.float64]:
    """One run of the robot simulator: the occupancy trace, columns t, outside, r0, r1, ..."""

def protocol_info(protocol: Optional[Path] = None, *, protocol_toml: Optional[str] = None,
                  trials: Optional[Int] = None) -> ProtocolInfo: ...

def gene_bounds() -> GeneBounds: ...

def repeat_seeds(seed: Int, repeat: Int) -> RepeatSeeds: ...

def start_point(seed: Int, repeat: Int,
                box: Union[Sequence[Tuple[Number, Number]], numpy.typing.NDArray[Any]]) -> list[float]:
    """One uniform draw per (lo, hi) of the box (finite, lo < hi)."""

def quantile(values: Numbers, q: Number) -> float:
    """Type-7 quantile; inf allowed, NaN or an empty sequence a ValueError."""

def wilcoxon(a: Numbers, b: Numbers) -> Wilcoxon:
    """Two-sided paired signed-rank test of a − b (at least one pair)."""

def holm(p: Numbers) -> list[float]: ...

# A space for optimize and AskTell: {name: (low, high)} for a real, or {name: {"type": "real" |
# "integer" | "log" | "categorical", "low": .., "high": .., "choices": [str, ...], "default": ..}};
# or the path of a space file (TOML [[parameters]], docs/parameters.md).
Space = Union[Mapping[str, Union[Tuple[Number, Number], Sequence[Number], Mapping[str, Any]]], Path]
# A point as fn gets it: each parameter of the space by name, a real as float, an integer as int,
# a categorical as its choice.
Point = dict[str, Union[float, int, str]]
Direction = Literal["maximize", "minimize"]

class Best(TypedDict):
    params: Point
    value: float

class OptimizeResult(TypedDict):
    params: Point
    value: float
    evaluations: int
    values: list[float]
    optimizer: str
    direction: str
    seed: int
    budget: int
    stops: list[str]
    wall_s: float
    out: Optional[Path]

def optimize(fn: Callable[[Point], Number], space: Space, *, optimizer: str = "ga", budget: Int = 1000,
             seed: Int = 1, direction: Direction = "maximize", out: Optional[Path] = None, replace: bool = False,
             population: Optional[Int] = None) -> OptimizeResult:
    """Tunes fn's parameters with one of swarmtune's optimisers; fn(params) -> a finite number."""

class AskTell:
    """An optimiser driven from outside: ask() a point, tell(point, value)."""
    def __init__(self, space: Space, *, optimizer: str = "ga", seed: Int = 1, direction: Direction = "maximize",
                 budget: Optional[Int] = None, population: Optional[Int] = None) -> None: ...
    def ask(self) -> Optional[Point]:
        """The next point, or None once the run is over."""
    def tell(self, params: Point, value: Number) -> None: ...
    @property
    def best(self) -> Optional[Best]: ...
    @property
    def evaluations(self) -> int: ...
    @property
    def outstanding(self) -> list[Point]: ...
    def write(self, out: Path, *, replace: bool = False) -> None:
        """The run folder of what has been told (evaluations.csv, best.json)."""
