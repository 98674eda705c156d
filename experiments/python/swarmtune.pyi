# Type stubs for the compiled module `swarmtune` (experiments/python/module.cpp), installed beside
# it. tests/python/module_test.py checks that every function the module has is declared here with
# the same parameter names, and nothing else.
from typing import Any, Mapping, Optional, Sequence, Tuple, TypedDict, Union

import numpy
import numpy.typing

__version__: str

Number = Union[int, float]
Params = Mapping[str, Number]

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

def evaluate(params: Params, *, trials: Optional[int] = None, seed: int = 1, threads: int = 0,
             protocol: Optional[str] = None, protocol_toml: Optional[str] = None, engine: str = "robot",
             round: int = 0, stream: str = "trial") -> dict[str, Any]:
    """The paper's fitness of one genotype; the dict `swarmtune evaluate --json` prints."""

def evaluate_json(params: Params, *, trials: Optional[int] = None, seed: int = 1, threads: int = 0,
                  protocol: Optional[str] = None, protocol_toml: Optional[str] = None, engine: str = "robot",
                  round: int = 0, stream: str = "trial") -> str:
    """evaluate(), as the exact JSON text `swarmtune evaluate --json` prints."""

def simulate(params: Optional[Params] = None, *, scenario: Optional[str] = None, seed: int = 1,
             robots: Optional[int] = None, duration: Optional[Number] = None) -> numpy.typing.NDArray[numpy.float64]:
    """One run of the robot simulator: the occupancy trace, columns t, outside, r0, r1, ..."""

def protocol_info(protocol: Optional[str] = None, *, protocol_toml: Optional[str] = None,
                  trials: Optional[int] = None) -> ProtocolInfo: ...

def gene_bounds() -> GeneBounds: ...

def repeat_seeds(seed: int, repeat: int) -> RepeatSeeds: ...

def start_point(seed: int, repeat: int, box: Sequence[Tuple[Number, Number]]) -> list[float]: ...

def quantile(values: Sequence[Number], q: Number) -> float: ...

def wilcoxon(a: Sequence[Number], b: Sequence[Number]) -> Wilcoxon: ...

def holm(p: Sequence[Number]) -> list[float]: ...
