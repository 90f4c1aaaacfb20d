"""Type stubs of luz's native module (crates/luz-py/src/lib.rs); import from ``luz``."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

#: Lobe names (and "delta", "smooth") → bits of ``Bsdf.flag_bits`` and ``BsdfSamples.lobe``.
BSDF_FLAGS: Dict[str, int]

_Path = Union[str, os.PathLike]
_Define = Union[str, int, float, bool]
_Array = npt.ArrayLike

class SceneError(ValueError):
    """A scene or BSDF luz cannot load; the message starts with file:line:col."""

    file: Optional[str]
    line: Optional[int]
    col: Optional[int]

class Scene:
    """A loaded Mitsuba 3 scene."""

    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def spp(self) -> int:
        """The ``<sampler>``'s sample_count (the default of ``render``)."""
    @property
    def seed(self) -> int: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def name(self) -> str: ...

def load_file(path: _Path, **defines: _Define) -> Scene:
    """Loads a scene file; keyword arguments override its ``<default>``s (``-D name=value``)."""

def load_string(xml: str, **defines: _Define) -> Scene:
    """Loads a scene from XML text (file names relative to the current directory)."""

def _render(
    scene: Scene,
    spp: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    time: Optional[float] = None,
) -> Tuple[npt.NDArray[np.float32], int, Optional[int], int, bool, float, int]: ...
def _write(path: _Path, img: _Array, attributes: Optional[List[Tuple[str, str]]] = None) -> None: ...
def read(path: _Path) -> npt.NDArray[np.float32]:
    """Reads an EXR's first RGB(A) layer as an (H, W, 4) float32 array."""

class BiasReport:
    """Verdict of ``bias_test``."""

    passed: bool
    alpha: float
    tests: int
    #: (block x, block y, channel, p, mean of renders, mean of reference) per failed test.
    failures: List[Tuple[int, int, int, float, float, float]]
    min_p: float
    min_at: Tuple[int, int, int]
    block: int

def bias_test(
    renders: Sequence[_Array],
    reference: Sequence[_Array],
    blocks: int = 16,
    alpha: float = 0.01,
) -> BiasReport:
    """Welch t-test per ``blocks``² pixel block and channel between ≥ 2 independent renders
    and ≥ 2 independent references, at familywise level ``alpha`` (Bonferroni)."""

class BsdfSamples:
    """Result of ``Bsdf.sample``: one row per draw."""

    wo: npt.NDArray[np.float32]
    weight: npt.NDArray[np.float32]
    pdf: npt.NDArray[np.float32]
    eta: npt.NDArray[np.float32]
    lobe: npt.NDArray[np.uint32]
    valid: npt.NDArray[np.bool_]

class Bsdf:
    """A BSDF in luz's local frame (z = normal); ``eval`` has NO cosine (Mitsuba's has)."""

    @property
    def flags(self) -> List[str]: ...
    @property
    def flag_bits(self) -> int: ...
    @property
    def xml(self) -> str: ...
    def eval(
        self, wi: _Array, wo: _Array, uv: Optional[_Array] = None, mode: str = "radiance"
    ) -> npt.NDArray[np.float32]:
        """f(wi, wo) without the cosine, (N, 3); wi, wo: (N, 3) or (3,) unit vectors."""
    def pdf(
        self, wi: _Array, wo: _Array, uv: Optional[_Array] = None, mode: str = "radiance"
    ) -> npt.NDArray[np.float32]:
        """Solid-angle pdf of wo given wi, (N,)."""
    def sample(
        self,
        wi: _Array,
        u1: _Array,
        u2: _Array,
        uv: Optional[_Array] = None,
        mode: str = "radiance",
    ) -> BsdfSamples:
        """Draws wo given wi; u1 (N,) and u2 (N, 2) in [0, 1]."""
    def albedo(
        self,
        theta_i: Optional[Union[float, Sequence[float], _Array]] = None,
        samples: int = 100000,
        seed: int = 0,
    ) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
        """(mean, standard error) of ∫ f |cos θo| dωo at θi degrees (None: luz bsdf's angles)."""
    def chi2(
        self,
        theta_i: float,
        phi_i: Optional[float] = None,
        samples: int = 40000,
        res: int = 10,
        seed: int = 0,
    ) -> Dict[str, Any]:
        """χ² test of sample() against pdf() at (θi, φi) degrees: p_value, statistic, dof, …"""
    def reciprocity(self, pairs: int = 100000, seed: int = 0) -> Dict[str, Any]:
        """max relative |f(wi, wo) − f(wo, wi)|: worst, pairs, worst_case."""
    def scan(self, grid: int = 12, seed: int = 0) -> Dict[str, Any]:
        """NaN/Inf/negative counts of eval, pdf, sample over a grid of directions."""
    def check(self, samples: int = 100000, seed: int = 0) -> Dict[str, Any]:
        """Everything ``luz bsdf`` prints: flags, albedo, reciprocity, chi2, scan."""

def load_bsdf(xml: str) -> Bsdf:
    """Builds one ``<bsdf>`` element given as XML text."""

def load_bsdf_file(path: _Path, id: str, **defines: _Define) -> Bsdf:
    """Builds the ``<bsdf id=…>`` of a scene file."""

def bsdf_names() -> List[str]:
    """Every registered BSDF type name."""
