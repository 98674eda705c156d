# Type stubs for the compiled module `swarmtune` (experiments/python/module.cpp), installed beside
# it. tests/python/module_test.py checks that every function the module has is declared here with
# the same parameter names, and nothing else.
import os
from typing import Any, Mapping, Optional, Sequence, Tuple, TypedDict, Union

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
