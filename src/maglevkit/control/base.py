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
:meth:`Controller.set_state` restores one, :meth:`Controller.reset` starts afresh
(:meth:`Controller.fresh_state` gives that state without changing the controller).

A controller class names its :class:`~maglevkit.control.law.Law` (``law = ...``) and its
kernel; the law's declaration gives the constructor's keywords and their checks, the
packed parameters, the start state, ``state_names``, ``limit_columns``,
``reference_slots``, the parameter list of the class docstring and ``repr``.
"""

from __future__ import annotations

import copy
import inspect
from typing import Any, ClassVar

import numpy as np
from numba import njit

from maglevkit.control.law import Law
from maglevkit.errors import MaglevError
from maglevkit.validate import positive


@njit
def limit(u, lo, hi):
    """``u`` clipped to ``[lo, hi]`` (A): the command limits every controller applies."""
    return min(max(u, lo), hi)


class Controller:
    """Base class of every discrete-time controller.

    A subclass sets ``law`` (its :class:`~maglevkit.control.law.Law`) and ``kernel``;
    everything else follows from the law. A controller without a law (a compiled C
    export) sets the class attributes itself and overrides :meth:`_param_matrix` and
    :meth:`_initial_state`.

    Attributes
    ----------
    law : Law or None
        The declaration of the control law.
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
    values : dict
        The checked parameters by name (a law's controller): each a (1,) or (n,) float
        array, a choice its string.
    """

    law: ClassVar[Law | None] = None
    name: ClassVar[str] = "controller"
    kernel: ClassVar[Any] = None
    state_names: ClassVar[tuple[str, ...]] = ()
    reference_slots: ClassVar[tuple[int, ...]] = ()
    limit_columns: ClassVar[tuple[int, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        law = cls.__dict__.get("law")
        if law is None:
            return
        cls.name = law.name
        cls.state_names = law.state.names
        cls.limit_columns = law.limit_columns
        cls.reference_slots = law.reference_slots
        cls.__doc__ = (cls.__doc__ or "").rstrip() + law.numpydoc()
        keyword = inspect.Parameter.KEYWORD_ONLY
        cls.__signature__ = inspect.Signature(
            [inspect.Parameter("sample_time", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
            + [
                inspect.Parameter(p.name, keyword)
                if p.required
                else inspect.Parameter(p.name, keyword, default=p.default)
                for p in law.params
            ]
        )

    def __init__(self, sample_time: float, **params: Any) -> None:
        self.sample_time = positive("sample_time", sample_time)
        law = type(self).law
        if law is None:
            if params:
                raise TypeError(f"{type(self).__name__} takes no parameters; got {list(params)}")
            self.values: dict[str, Any] = {}
            self._state = np.zeros((1, len(self.state_names)))
            return
        self.values = law.validate(params)
        self.name = law.controller_name(self.values)
        self._params = law.pack(self.values, self.sample_time)
        self.reset()

    def _param_matrix(self) -> np.ndarray:
        """Parameters as a float64 array of shape (1, n_p) or (n, n_p)."""
        return self._params

    def _initial_state(self, y0: np.ndarray) -> np.ndarray:
        """The state (n, n_s) for runs whose first measurement is ``y0`` (n,) in m."""
        return type(self).law.initial_state(self.values, y0)

    def parameters(self) -> dict[str, Any]:
        """The parameters of a single-run controller as plain values (floats, strings).

        Raises
        ------
        MaglevError
            For a batch (per-run values): a file or an export holds one controller.
        """
        if self.batch_size != 1:
            raise MaglevError(
                f"a controller must hold one parameter set here; it holds {self.batch_size}"
            )
        return {k: v if isinstance(v, str) else float(v[0]) for k, v in self.values.items()}

    def __repr__(self) -> str:
        law = type(self).law
        if law is None:
            return f"{type(self).__name__}({self.name!r}, sample_time={self.sample_time:g} s)"
        shown = [] if self.name == law.name else [repr(self.name)]
        for p in law.params:
            if p.main and p.is_choice:
                shown.append(f"{p.name}={self.values[p.name]!r}")
            elif p.main:
                v = self.values[p.name]
                text = ", ".join(f"{x:.4g}" for x in v)
                text = text if v.size == 1 else f"[{text}]"
                shown.append(f"{p.name}={text}{' ' + p.unit if p.unit else ''}")
        shown.append(f"sample_time={self.sample_time:g} s")
        return f"{type(self).__name__}({', '.join(shown)})"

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
        self._state = self.fresh_state(n, y0)

    def fresh_state(self, n: int | None = None, y0: Any = 0.0) -> np.ndarray:
        """The state (n, n_s), float64, C-contiguous, that :meth:`reset` with the same
        arguments starts from; this controller is not changed."""
        size = self.batch_size
        n = size if n is None else int(n)
        if size not in (1, n):
            raise MaglevError(
                f"n must match the controller's {size} per-run parameter sets; got {n}"
            )
        start = np.empty(n)
        start[...] = y0  # a scalar, (1,) or (n,); a ValueError for any other shape
        return np.ascontiguousarray(self._initial_state(start), dtype=float)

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
        # The kernel is called from Python, run by run: a compiled loop that takes the
        # kernel as an argument is not kept by Numba's cache, and compiled afresh in every
        # process it cost 0.3-0.4 s at the first update.
        kernel, p, s = type(self).kernel, self.params, self._state
        return np.array([
            kernel(p[0] if p.shape[0] == 1 else p[k], s[k], y[k], r[k]) for k in range(n)
        ])

    def copy(self) -> Controller:
        """An independent copy, state included."""
        return copy.deepcopy(self)
