"""The controller protocol: one update per sample, on a batch of n independent runs.

A controller is a small object around a compiled *kernel*::

    u = kernel(p, s, y, r)

for one run, where ``p`` is that run's parameter vector (n_p,), ``s`` its state vector
(n_s,), updated in place, ``y`` the measured position in m, ``r`` the command (set-point)
in m, and ``u`` the coil-current command in A. The kernel is a Numba ``@njit`` function
of scalars, so the simulator can call it inside its compiled loop and a real-time runner
can call it through :meth:`Controller.update`: the same logic runs in both places.

Parameters may differ per run: ``params`` is (1, n_p) for shared gains, or (n, n_p).
State is explicit: :attr:`Controller.state` is a copy of the (n, n_s) array,
:meth:`Controller.set_state` restores one, :meth:`Controller.reset` starts afresh.
"""

from __future__ import annotations

import abc
import copy
from typing import Any, ClassVar

import numpy as np
from numba import njit

from maglevkit.errors import MaglevError
from maglevkit.validate import finite


@njit
def limit(u, lo, hi):
    """``u`` clipped to ``[lo, hi]`` (A): the command limits every controller applies."""
    return min(max(u, lo), hi)


def per_run(name: str, value: Any, check: Any = finite) -> np.ndarray:
    """A scalar or a (n,) array of per-run values as a 1-D float array, each checked.

    Parameters
    ----------
    name : str
        The parameter's name, used in error messages (``"kp"``, or ``"kp[3]"`` for one
        element of an array).
    value : float or array_like (n,)
        One value shared by every run, or one value per run.
    check : callable
        A check of :mod:`maglevkit.validate` with the signature ``check(name, x)``.

    Returns
    -------
    numpy.ndarray (1,) or (n,)
        The checked values, float64.
    """
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise MaglevError(
            f"{name} must be a number or a 1-D array of numbers; got {value!r}"
        ) from None
    if arr.ndim > 1 or arr.size == 0:
        raise MaglevError(
            f"{name} must be a number or a non-empty 1-D array; got shape {arr.shape}"
        )
    flat = arr.reshape(-1)
    for k, x in enumerate(flat):
        check(name if arr.ndim == 0 else f"{name}[{k}]", x)
    return flat


def batch_length(arrays: dict[str, Any]) -> int:
    """The common number of runs n of per-run arrays whose first dimension is 1 or n.

    Raises
    ------
    MaglevError
        If two arrays have different lengths other than 1; the message names them.
    """
    sizes = {name: np.shape(a)[0] for name, a in arrays.items() if np.shape(a)[0] != 1}
    if len(set(sizes.values())) > 1:
        detail = ", ".join(f"{name} has {size}" for name, size in sizes.items())
        raise MaglevError(f"per-run parameters must all have the same length n; {detail}")
    return next(iter(sizes.values()), 1)


def pack(columns: dict[str, Any]) -> np.ndarray:
    """Per-run columns broadcast into a parameter matrix (1, n_p) or (n, n_p).

    Parameters
    ----------
    columns : dict of str to array_like
        Each entry a (1,) or (n,) array (one column), or a (1, k) or (n, k) array
        (k columns), in the order of the parameter layout.

    Returns
    -------
    numpy.ndarray (1, n_p) or (n, n_p)
        float64, C-contiguous.
    """
    blocks = {name: np.asarray(v, dtype=float) for name, v in columns.items()}
    blocks = {name: (b[:, None] if b.ndim == 1 else b) for name, b in blocks.items()}
    n = batch_length(blocks)
    return np.ascontiguousarray(
        np.hstack([np.broadcast_to(b, (n, b.shape[1])) for b in blocks.values()])
    )


@njit
def _update_batch(kernel, P, S, y, r, out):
    shared = P.shape[0] == 1
    for k in range(S.shape[0]):
        out[k] = kernel(P[0] if shared else P[k], S[k], y[k], r[k])


class Controller(abc.ABC):
    """Base class of every discrete-time controller.

    Subclasses set the class attributes and implement :meth:`_param_matrix` and
    :meth:`_initial_state`.

    Attributes
    ----------
    name : str
        A short identifier (``"pd"``, ``"mpd"``, ``"tdc"``, ...).
    kernel : numba dispatcher
        ``kernel(p, s, y, r) -> u`` as described in the module docstring.
    state_names : tuple of str
        The meaning of each column of the state array.
    reference_slots : tuple of int
        Columns of the state that hold the reference model's position and velocity
        (m, m/s), or ``()`` for a controller without a reference model.
    limit_columns : tuple of int
        Columns of the parameters that hold the command limits ``u_min, u_max`` (A).
    sample_time : float
        The sampling period Ts in s that the kernel was built for.
    """

    name: ClassVar[str] = "controller"
    kernel: ClassVar[Any] = None
    state_names: ClassVar[tuple[str, ...]] = ()
    reference_slots: ClassVar[tuple[int, ...]] = ()
    limit_columns: ClassVar[tuple[int, ...]] = ()

    def __init__(self, sample_time: float) -> None:
        from maglevkit.validate import positive

        self.sample_time = positive("sample_time", sample_time)
        self._state = np.zeros((1, len(self.state_names)))

    # -- to be provided by subclasses -------------------------------------------------
    @abc.abstractmethod
    def _param_matrix(self) -> np.ndarray:
        """Parameters as a float64 array of shape (1, n_p) or (n, n_p)."""

    @abc.abstractmethod
    def _initial_state(self, y0: np.ndarray) -> np.ndarray:
        """The state (n, n_s) for runs whose first measurement is ``y0`` (n,) in m."""

    # -- the protocol ---------------------------------------------------------------
    @property
    def params(self) -> np.ndarray:
        """Parameter matrix (1, n_p) or (n, n_p), float64, C-contiguous."""
        return np.ascontiguousarray(self._param_matrix(), dtype=float)

    @property
    def batch_size(self) -> int:
        """The number of runs the parameters fix (1 when they are shared)."""
        return self.params.shape[0]

    def reset(self, n: int | None = None, y0: Any = 0.0) -> None:
        """Start afresh for ``n`` runs (default: the parameters' batch size).

        ``y0`` (scalar or (n,), m) is the first measured position: the estimators and the
        reference model start at rest there.
        """
        n = self.batch_size if n is None else int(n)
        if self.batch_size not in (1, n):
            raise MaglevError(
                f"n must match the controller's {self.batch_size} per-run parameter sets; got {n}"
            )
        y0 = np.broadcast_to(np.asarray(y0, dtype=float), (n,)).copy()
        self._state = np.ascontiguousarray(self._initial_state(y0), dtype=float)

    @property
    def state(self) -> np.ndarray:
        """A copy of the state, shape (n, n_s)."""
        return self._state.copy()

    def set_state(self, state: Any) -> None:
        """Restore a state of shape (n, n_s) read earlier from :attr:`state`."""
        s = np.asarray(state, dtype=float)
        if s.ndim != 2 or s.shape[1] != len(self.state_names):
            raise MaglevError(
                f"state must have shape (n, {len(self.state_names)}); got shape {s.shape}"
            )
        self._state = np.ascontiguousarray(s.copy())

    def update(self, y: Any, r: Any) -> np.ndarray:
        """One sample: positions ``y`` (n,) m and commands ``r`` (n,) m -> currents (n,) A."""
        n = self._state.shape[0]
        y = np.ascontiguousarray(np.broadcast_to(np.asarray(y, dtype=float), (n,)))
        r = np.ascontiguousarray(np.broadcast_to(np.asarray(r, dtype=float), (n,)))
        out = np.empty(n)
        _update_batch(type(self).kernel, self.params, self._state, y, r, out)
        return out

    def copy(self) -> Controller:
        """An independent copy, state included."""
        return copy.deepcopy(self)
