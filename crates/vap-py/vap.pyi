"""Virtual Attention Points: encode demonstrated trajectories as the n+1 points of an
N-Bernstein basis (VAP Studio's Rust core).

Arrays go in as anything numpy.asarray turns into float64 (lists, float32, non-contiguous
views) and come back as new float64 arrays, one row per sample or point. Every error is a
ValueError whose message is the `vap` command line's: what it is about (a file, or the
argument), then the problem, e.g. "X: order 30 needs at least 31 samples (order + 1), got 10".
The numerics release the GIL.
"""

from os import PathLike
from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = npt.ArrayLike
Array = npt.NDArray[np.float64]

class Demonstration:
    """One demonstration: times `t` (m,) in seconds, positions `X` (m, d), `dims`, `name`;
    `file` and `index` (1-based) say where vap.load found it."""

    def __init__(
        self,
        X: ArrayLike,
        t: Optional[ArrayLike] = None,
        rate: Optional[float] = None,
        dims: Optional[Sequence[str]] = None,
        name: Optional[str] = None,
    ) -> None: ...
    @property
    def t(self) -> Array: ...
    @property
    def X(self) -> Array: ...
    @property
    def dims(self) -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def file(self) -> Optional[str]: ...
    @property
    def index(self) -> int: ...
    @property
    def duration(self) -> float: ...
    def __len__(self) -> int: ...

class Encoding:
    """The n+1 points (source, VAPs, sink) of a basis, and how they were found."""

    @property
    def points(self) -> Array:
        """P, (n+1, d): the source first, the VAPs, the sink last."""
    @property
    def delta(self) -> Optional[float]:
        """δ of the N-Bernstein basis; None for the others."""
    @property
    def delta_auto(self) -> bool: ...
    @property
    def basis(self) -> str: ...
    @property
    def order(self) -> int: ...
    @property
    def endpoints(self) -> str: ...
    @property
    def fit(self) -> str:
        """"free" or "near"."""
    @property
    def reach(self) -> Optional[float]:
        """The farthest inner VAP's distance from the path over the path's extent."""
    @property
    def reach_limit(self) -> Optional[float]: ...
    @property
    def timing(self) -> Dict[str, Any]:
        """When the VAPs are attended: {"kind" ("uniform" or "warped"), "skew", "ends" (the
        warp's s and k; None when uniform), "attention_times" (n+1 τ_i in normalised time)}."""
    @property
    def error(self) -> Optional[Dict[str, float]]:
        """{"l2", "rmse", "max"} of F − P·A on the samples; None when there are none."""
    @property
    def manipulability(self) -> float:
        """μ = s_max/s_min of the basis on max(1000, n+1) uniform samples (inf if singular)."""
    @property
    def dims(self) -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def start(self) -> float:
        """When the movement starts, in seconds."""
    @property
    def duration(self) -> float:
        """How long the movement lasts, in seconds."""
    @property
    def clone_info(self) -> Optional[Dict[str, Any]]:
        """For a clone: {"method", "original_sink", "original_source", "loss", "fallback_dims"}."""
    @property
    def demonstration(self) -> Optional[Demonstration]: ...
    @overload
    def decode(
        self, t: Optional[ArrayLike] = None, derivatives: Literal[0] = 0,
        rate: Optional[float] = None,
    ) -> Array: ...
    @overload
    def decode(
        self, t: Optional[ArrayLike] = None, *, derivatives: Literal[1],
        rate: Optional[float] = None,
    ) -> Tuple[Array, Array]: ...
    @overload
    def decode(
        self, t: Optional[ArrayLike] = None, *, derivatives: Literal[2],
        rate: Optional[float] = None,
    ) -> Tuple[Array, Array, Array]: ...
    @overload
    def decode(
        self, t: Optional[ArrayLike], derivatives: int, rate: Optional[float] = None
    ) -> Union[Array, Tuple[Array, Array], Tuple[Array, Array, Array]]: ...
    @property
    def orientation(self) -> Optional[Dict[str, Any]]:
        """For a pose: {"dims", "chart" ("quaternion" or "vector"), "reference" (3, 3)}."""
    # For a pose: rotation matrices (m, 3, 3) at the times `decode` takes; with derivatives
    # the angular velocity (m, 3) in rad/s and its derivative, in the reference's frame.
    @overload
    def rotations(
        self, t: Optional[ArrayLike] = None, derivatives: Literal[0] = 0,
        rate: Optional[float] = None,
    ) -> Array: ...
    @overload
    def rotations(
        self, t: Optional[ArrayLike] = None, *, derivatives: Literal[1],
        rate: Optional[float] = None,
    ) -> Tuple[Array, Array]: ...
    @overload
    def rotations(
        self, t: Optional[ArrayLike] = None, *, derivatives: Literal[2],
        rate: Optional[float] = None,
    ) -> Tuple[Array, Array, Array]: ...
    @overload
    def rotations(
        self, t: Optional[ArrayLike], derivatives: int, rate: Optional[float] = None
    ) -> Union[Array, Tuple[Array, Array], Tuple[Array, Array, Array]]: ...
    def to_document(self) -> str:
        """The VAP document (JSON) the editor reads and exports."""
    @staticmethod
    def from_document(text: Union[str, bytes], name: str = "document") -> "Encoding":
        """The encoding a VAP document holds; `name` names it in messages."""

class PeriodicEncoding:
    """A repeated movement on the periodic basis (docs/method.md §17): a closed polygon of n
    points, one cycle of `period` seconds from phase 0 at `start`; the curve repeats."""

    @property
    def points(self) -> Array:
        """P, (n, d): point i attended at phase i/n."""
    @property
    def order(self) -> int:
        """n, the number of points."""
    @property
    def delta(self) -> float: ...
    @property
    def delta_auto(self) -> bool: ...
    @property
    def period(self) -> float:
        """One cycle's length in seconds."""
    @property
    def period_source(self) -> str:
        """"whole" (the recording is one cycle), "given" or "estimated"."""
    @property
    def start(self) -> float:
        """The time of phase 0, in seconds (the first sample's)."""
    @property
    def duration(self) -> float:
        """How long the recording lasts, in seconds."""
    @property
    def cycles(self) -> float:
        """The recording's duration over the period."""
    @property
    def error(self) -> Optional[Dict[str, float]]:
        """{"l2", "rmse", "max"}: ‖F − P·Z‖_F, its rmse over all samples and dims, the largest
        distance of a sample from the curve; None when there are no samples."""
    @property
    def dims(self) -> List[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def demonstration(self) -> Optional[Demonstration]: ...
    # Any times: the movement repeats. With `rate`, from the start until `until` (default: the
    # end of the recording).
    @overload
    def decode(
        self, t: Optional[ArrayLike] = None, derivatives: Literal[0] = 0,
        rate: Optional[float] = None, until: Optional[float] = None,
    ) -> Array: ...
    @overload
    def decode(
        self, t: Optional[ArrayLike] = None, *, derivatives: Literal[1],
        rate: Optional[float] = None, until: Optional[float] = None,
    ) -> Tuple[Array, Array]: ...
    @overload
    def decode(
        self, t: Optional[ArrayLike] = None, *, derivatives: Literal[2],
        rate: Optional[float] = None, until: Optional[float] = None,
    ) -> Tuple[Array, Array, Array]: ...
    @overload
    def decode(
        self, t: Optional[ArrayLike], derivatives: int, rate: Optional[float] = None,
        until: Optional[float] = None,
    ) -> Union[Array, Tuple[Array, Array], Tuple[Array, Array, Array]]: ...
    def to_document(self) -> str:
        """The VAP document (JSON) of `vap encode --periodic --document`."""
    @staticmethod
    def from_document(text: Union[str, bytes], name: str = "document") -> "PeriodicEncoding":
        """The periodic encoding a VAP document holds (basis kind "periodic")."""

class Dmp:
    """A DMP fitted to one demonstration (the baseline of `vap dmp`)."""

    @property
    def weights(self) -> Array:
        """(d, K)."""
    @property
    def error(self) -> Dict[str, float]: ...
    @property
    def start(self) -> Array: ...
    @property
    def goal(self) -> Array: ...
    @property
    def duration(self) -> float: ...
    @property
    def unscaled_dims(self) -> List[int]: ...
    @property
    def dims(self) -> List[str]: ...
    def rollout(
        self,
        t: Optional[ArrayLike] = None,
        goal: Optional[ArrayLike] = None,
        start: Optional[ArrayLike] = None,
        duration: Optional[float] = None,
        derivatives: int = 0,
    ) -> Union[Array, Tuple[Array, Array], Tuple[Array, Array, Array]]: ...

class Features:
    """The skill features of a set: one row per demonstration."""

    @property
    def names(self) -> List[str]:
        """The p column names (dev_<dim>_<k>, log_kappa_min, log_kappa_max, log_kappa_fft_<k>)."""
    @property
    def values(self) -> Array:
        """(N, p)."""
    @property
    def groups(self) -> List[str]:
        """Each column's group: "deviation", "kappa-range" or "kappa-spectrum"."""
    def embed(
        self,
        method: str = "pca",
        scale: str = "groups",
        perplexity: float = 30.0,
        seed: int = 1,
        iterations: int = 1000,
    ) -> Array:
        """(N, 2) coordinates, as `vap features --embed`: "pca" or "tsne" (exact, seeded)."""
    def __len__(self) -> int: ...

def encode(
    X: Union[ArrayLike, Demonstration],
    t: Optional[ArrayLike] = None,
    rate: Optional[float] = None,
    order: int = 20,
    basis: str = "nbernstein",
    delta: Union[str, float] = "auto",
    endpoints: str = "pinned",
    fit: str = "free",
    reach: float = 0.1,
    timing: str = "uniform",
    dims: Optional[Sequence[str]] = None,
    name: Optional[str] = None,
) -> Encoding:
    """Encodes a demonstration as n+1 points, as `vap encode` does. X: an (m, d) array (or a
    Demonstration); t: the m times in seconds, or `rate` in Hz; neither: uniform on [0, 1] s.
    basis: "nbernstein", "bernstein" or "power"; delta: "auto" or a positive number
    (N-Bernstein only); endpoints: "pinned" or "paper"; fit: "free" or "near" (every VAP
    within `reach` × the path's extent of the path); timing: "uniform" (VAP i at i/n) or
    "warped" (a two-parameter time warp fitted with δ, `vap encode --timing warped`)."""

def encode_all(
    demos: Sequence[Union[ArrayLike, Demonstration]],
    order: int = 20,
    basis: str = "nbernstein",
    delta: Union[str, float] = "auto",
    endpoints: str = "pinned",
    fit: str = "free",
    reach: float = 0.1,
    timing: str = "uniform",
) -> List[Encoding]:
    """Encodes a list of demonstrations in order, as `vap encode` encodes a batch (the δ search
    shares its grid fits from six demonstrations on one time grid). One thread, GIL released."""

def encode_periodic(
    X: Union[ArrayLike, Demonstration],
    t: Optional[ArrayLike] = None,
    rate: Optional[float] = None,
    order: int = 15,
    delta: Union[str, float] = "auto",
    period: Union[None, str, float] = None,
    dims: Optional[Sequence[str]] = None,
    name: Optional[str] = None,
) -> PeriodicEncoding:
    """Encodes a repeated movement on the periodic basis, as `vap encode --periodic` does:
    `order` points (at least 3) form a closed polygon. period: None (the whole recording is one
    cycle), a cycle's length in seconds, or "auto" (estimated from several cycles)."""

def load(
    path: Union[str, "PathLike[str]"],
    rate: Optional[float] = None,
    arm: str = "slave_right",
    group: str = "position",
) -> List[Demonstration]:
    """Every demonstration in a file: CSV/TSV (a time column, or `rate` in Hz), LASA .mat (7),
    JIGSAWS kinematics .txt (`arm`: master_left, master_right, slave_left, slave_right;
    `group`: position, rotation, linear_velocity, angular_velocity, gripper, all), a VAP
    document .json (its samples)."""

def clone(
    encoding: Encoding,
    sink: ArrayLike,
    source: Optional[ArrayLike] = None,
    method: str = "shape",
    sink_rotation: Optional[ArrayLike] = None,
) -> Encoding:
    """Moves the sink to `sink` (after translating the source to `source`) keeping the shape,
    as `vap clone` does: method "shape", "cosine" (the paper's) or "ramp". For a pose the
    orientation follows by the ramp; `sink_rotation` (3, 3) is the new end orientation, and
    `sink` then gives the other dims only."""

def manipulability(
    basis: str, order: int, delta: Optional[float] = None, samples: int = 1000
) -> float:
    """μ = s_max/s_min of the basis matrix on `samples` uniform points of [0, 1]: basis
    "nbernstein" (needs delta), "bernstein", "power" or "dmp" (order = weights K)."""

def dmp(
    X: Union[ArrayLike, Demonstration],
    weights: int = 20,
    t: Optional[ArrayLike] = None,
    rate: Optional[float] = None,
    dims: Optional[Sequence[str]] = None,
    name: Optional[str] = None,
) -> Dmp:
    """Fits the DMP baseline (K weights per dim, default gains), as `vap dmp` does."""

def features(
    demos: Sequence[Union[ArrayLike, Demonstration]],
    order: int = 20,
    basis: str = "nbernstein",
    delta: Union[str, float] = "auto",
    endpoints: str = "pinned",
    fit: str = "free",
    reach: float = 0.1,
    deviation_len: int = 32,
    curvature_grid: int = 64,
    fft_bins: int = 8,
    curvature_from: str = "encoding",
    curvature_along: str = "arc_length",
    curvature_planes: bool = False,
    feature_groups: Optional[Sequence[str]] = None,
) -> Features:
    """The skill features of a set of demonstrations (all with the same dims), as
    `vap features` computes them; `feature_groups` from "deviation", "kappa_range",
    "kappa_spectrum" (default: all)."""

def optimize(
    demos: Sequence[Union[ArrayLike, Demonstration]],
    order: int = 20,
    basis: str = "nbernstein",
    delta: Union[str, float] = "auto",
    alpha: float = 5e-4,
    beta: float = 50.0,
    method: str = "shape",
    samples: Optional[int] = None,
    min_speed: float = 0.0,
    max_iterations: int = 1000,
) -> Dict[str, Any]:
    """One encoding for a set (every member cloned to the common source and sink, then
    min L_Recons + α·max κ + β·L_Energy), as `vap optimize` computes it: a dict of the command's
    JSON fields ("max_curvature", "energy", "recons", "points", "delta", "source", "sink",
    "start", "optimum", "iterations", "converged", "stop", …) and "encoding" (an Encoding, whose
    `to_document()` carries the mean of the cloned demonstrations as its samples, as the editor's
    optimised set does)."""
