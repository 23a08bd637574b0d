"""wingfarm from Python: physically simulated bird flight (Wu & Popović 2003).

The native module (``wingfarm._native``, built from the Rust crate with PyO3) does the work; this
package gives its results as dataclasses of numpy arrays and adds readers of the files the command
line writes (:mod:`wingfarm.io`) and drivers for outside optimizers (:mod:`wingfarm.optim`).

>>> import wingfarm
>>> flight = wingfarm.Flight.load("scenes/flights/eagle_cruise.toml")
>>> farm = wingfarm.Farm(flight, backend="cpu")
>>> scores = farm.evaluate(np.tile(flight.start_params(), (8, 1)))   # (8, 27) in, 8 scores out
>>> scores.energy.shape
(8,)

Units are SI (m, s, kg, rad) and frames are those of the CLI and its files (docs/python.md).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from os import PathLike
from typing import Optional, Sequence, Union

import numpy as np

from . import _native
from ._native import (
    PARAM_NAMES,
    TERM_NAMES,
    Flight,
    Flyer,
    SceneError,
    WingfarmError,
    __version__,
    list_adapters,
)

__all__ = [
    "PARAM_NAMES",
    "TERM_NAMES",
    "Farm",
    "Flight",
    "Flyer",
    "SceneError",
    "Scores",
    "Trajectory",
    "Verification",
    "WingfarmError",
    "list_adapters",
    "simulate",
    "verify",
    "__version__",
]

Scene = Union[str, "PathLike[str]", Flight, Flyer]


@dataclass(frozen=True)
class Scores:
    """The scores of N candidate wingbeats, row i for candidate i.

    Attributes:
        energy: (N,) E = Σ w·E_term; ``inf`` unless the candidate ended ``ok``.
        terms: (N, 6) the unweighted terms in :data:`TERM_NAMES` order (p m², v m²/s², q rad²,
            omega rad, u, b m²/s); ``inf`` unless ok.
        status: (N,) ``"ok"``, ``"diverged"`` or ``"invalid"`` (not simulated: a parameter not
            finite or outside [0, 1]).
        reason: why each invalid candidate is invalid (None for the others).
        diverged_t: (N,) time of divergence, s (NaN unless diverged).
        steps: (N,) simulation steps taken.
        end_t: (N,) time of the end state, s.
        end_q, end_v: (N, nq), (N, nv) the state at the wingbeat's end (at divergence for a
            diverged candidate, the start for an invalid one), model conventions.
        end_position, end_velocity: (N, 3) the trunk's centre of mass at the end, m and m/s,
            world frame (NaN unless ok).
        end_orientation: (N, 4) the trunk's orientation, unit quaternion [w, x, y, z] body → world.
    """

    energy: np.ndarray
    terms: np.ndarray
    status: np.ndarray
    reason: list
    diverged_t: np.ndarray
    steps: np.ndarray
    end_t: np.ndarray
    end_q: np.ndarray
    end_v: np.ndarray
    end_position: np.ndarray
    end_velocity: np.ndarray
    end_orientation: np.ndarray

    @classmethod
    def _from_native(cls, d: dict) -> "Scores":
        d = dict(d)
        d["status"] = np.asarray(d["status"], dtype=object)
        return cls(**d)

    def __len__(self) -> int:
        return len(self.energy)

    @property
    def ok(self) -> np.ndarray:
        """(N,) bool: which candidates ended ok."""
        return self.status == "ok"

    def best(self) -> int:
        """Index of the candidate with the lowest E (ValueError if none is ok)."""
        if not self.ok.any():
            raise ValueError("no candidate ended ok")
        return int(np.argmin(self.energy))

    def to_dataframe(self):
        """A pandas DataFrame: energy, e_p … e_b, status, steps, end position and velocity."""
        import pandas as pd

        cols = {"energy": self.energy}
        for k, name in enumerate(TERM_NAMES):
            cols[f"e_{name}"] = self.terms[:, k]
        cols["status"] = self.status
        cols["steps"] = self.steps
        for k, axis in enumerate("xyz"):
            cols[f"end_position_{axis}"] = self.end_position[:, k]
        for k, axis in enumerate("xyz"):
            cols[f"end_velocity_{axis}"] = self.end_velocity[:, k]
        return pd.DataFrame(cols)


class Farm:
    """Scores batches of candidate wingbeats for the first wingbeat of a flight scene.

    ``Farm(flight, backend="auto", adapter=None, batch=None)``: ``flight`` is a path or a
    :class:`Flight`; ``backend`` is ``"auto"`` (the GPU if wgpu finds an adapter, else the CPU,
    see :attr:`notice`), ``"gpu"`` (f32 WGSL kernels; an adapter is required) or ``"cpu"``
    (rayon over the f64 reference); ``adapter`` an index or part of a name
    (:func:`list_adapters`). The evaluator, and on the GPU its kernels, are built once per Farm:
    on the first :meth:`evaluate`, or now for batches up to ``batch`` candidates (a larger batch
    later rebuilds them once).

    Scores equal those of the Rust API (``BatchEvaluator::evaluate``) and of the CLI on the same
    backend bit for bit; a candidate's score does not depend on the batch it is in.
    """

    def __init__(
        self,
        flight: Union[str, "PathLike[str]", Flight],
        backend: str = "auto",
        adapter: Optional[str] = None,
        batch: Optional[int] = None,
    ):
        self._native = _native.Farm(flight, backend, adapter, batch)
        self.last_call_s = 0.0

    def evaluate(self, x) -> Scores:
        """Scores the rows of ``x``, an (N, 27) array of normalised wingbeat parameters
        (columns in :data:`PARAM_NAMES` order), in one batch. Returns :class:`Scores`."""
        clock = time.perf_counter()
        x = np.ascontiguousarray(x, dtype=np.float64)
        if x.ndim != 2:
            raise ValueError(f"candidates must have shape (N, 27), got {x.shape}")
        scores = Scores._from_native(self._native.evaluate(x))
        self.last_call_s = time.perf_counter() - clock
        return scores

    def prepare(self, n: int) -> None:
        """Builds the GPU kernels for batches of up to ``n`` candidates (nothing on the CPU)."""
        self._native.prepare(n)

    def describe(self) -> str:
        """The backend in use, e.g. ``cpu (f64, 2 threads)`` or ``gpu (llvmpipe …, Vulkan)``."""
        return self._native.describe()

    @property
    def backend(self) -> str:
        """``"cpu"`` or ``"gpu"``."""
        return self._native.backend

    @property
    def notice(self) -> Optional[str]:
        """Why the backend is not the one asked for (the CPU fallback of "auto"), or None."""
        return self._native.notice

    @property
    def flight(self) -> Flight:
        return self._native.flight

    def timings(self) -> dict:
        """Timing of the latest :meth:`evaluate`: ``rust_s`` (inside the Rust API's
        ``BatchEvaluator::evaluate``), ``native_s`` (the native call with its array
        conversions), ``python_s`` (the whole Python call); totals ``calls``, ``candidates``; and
        the evaluator's cumulative split ``upload``, ``dispatch``, ``readback``, ``host`` (s),
        ``dispatches``."""
        t = dict(self._native.timings())
        t["python_s"] = self.last_call_s
        return t

    def __repr__(self) -> str:
        return repr(self._native)


@dataclass(frozen=True)
class Trajectory:
    """A simulated trajectory, one row per state (the first row is the start state).

    Attributes:
        time: (T,) s.
        q: (T, nq) generalized positions, model conventions (free root: position m and unit
            quaternion [w, x, y, z] body → world; joints rad or m).
        v: (T, nv) generalized velocities, model conventions (free root: [ω_body, v_body]).
        columns: the trajectory CSV's column names (``wingfarm simulate --out``).
        table: (T, len(columns)) the CSV's values (free root linear velocity in the WORLD frame,
            as MuJoCo's qvel).
        dt: the time step, s. integrator: ``"euler"`` or ``"rk4"``.
    """

    time: np.ndarray
    q: np.ndarray
    v: np.ndarray
    columns: list
    table: np.ndarray
    dt: float
    integrator: str

    def to_dataframe(self):
        """The trajectory as a pandas DataFrame with the CSV's columns."""
        import pandas as pd

        return pd.DataFrame(self.table, columns=self.columns)


def simulate(
    scene: Scene,
    duration: float,
    dt: Optional[float] = None,
    integrator: Optional[str] = None,
    params=None,
    init: Optional[Sequence] = None,
    aero: bool = True,
) -> Trajectory:
    """Simulates a bird or flight scene on the f64 reference, as ``wingfarm simulate`` does.

    Args:
        scene: a path to a bird file or flight scene, a :class:`Flight` or a :class:`Flyer`.
        duration: simulated time, s (round(duration / dt) steps, at most 10 000 000).
        dt: time step, s; default the flight scene's (a bird file needs it).
        integrator: ``"euler"``, ``"rk2"`` (reference only) or ``"rk4"``; default the flight scene's, else ``"rk4"``.
        params: PD control toward this wingbeat, repeated: a parameter file path (U.toml) or 27
            values in [0, 1]; default the flight scene's ``params`` (none: zero joint torques).
        init: ``(q, v)`` in model conventions; default the flight scene's ``[initial]``, else the
            neutral pose at rest.
        aero: False switches the aerodynamics off.

    Raises:
        SceneError: an invalid scene or parameter file (the CLI's located message).
        WingfarmError: the state diverged (no trajectory), or the flyer cannot be set up.
    """
    d = _native.simulate(scene, duration, dt, integrator, params, init, aero)
    return Trajectory(**d)


@dataclass(frozen=True)
class Verification:
    """The f64 reference's verdict on one wingbeat (:func:`verify`).

    Attributes:
        status: ``"ok"`` or ``"diverged"``.
        energy: E; terms: (6,) in :data:`TERM_NAMES` order (inf when diverged).
        end_position, end_velocity: (3,) the trunk's centre of mass at the end, m, m/s, world.
        t0, t1: the simulated interval, s; steps: steps taken; dt: the verification's step, s.
    """

    status: str
    energy: float
    terms: np.ndarray
    end_position: np.ndarray
    end_velocity: np.ndarray
    t0: float
    t1: float
    steps: int
    dt: float
    term_dict: dict = field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "term_dict", dict(zip(TERM_NAMES, self.terms.tolist())))


def verify(flight: Union[str, "PathLike[str]", Flight], x, substeps: Optional[int] = None) -> Verification:
    """Re-simulates wingbeat ``x`` (27 values in [0, 1]) as the flight's first wingbeat on the
    f64 reference with RK4 and the step dt / ``substeps`` (default the flight's ``[optimize.verify]
    substeps``): how ``wingfarm optimize`` verifies its winners."""
    return Verification(**_native.verify(flight, x, substeps))


from . import io, optim  # noqa: E402  (the submodules use the names above)
