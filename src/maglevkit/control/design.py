"""Every default gain, computed from stated specifications on the sampled-data linear loop.

The plant is the linearization of eq. (6) at ``z0``: ``dz'' = a dz + b di`` with
``a = K_z / m`` (1/s^2) and ``b = K_i / m`` (m/(s^2 A)), held by a zero-order hold and sampled
every Ts. It has an unstable pole at ``+sqrt(a)`` (39.7 rad/s at 1 mm), so the PD must
stabilize it. The design works on the *implemented* controllers: their compiled kernels are
affine in their state and inputs (with the command limits lifted), so evaluating a kernel on
unit vectors gives its exact discrete state-space model (:func:`controller_statespace`), and
the closed loop, its poles, step response and margins follow from python-control.

Specifications (:class:`Specs`, every field a stated default):

* PD: settling time 0.16 s (2 % band, ``control.step_info``, section 4) with the closed-loop
  pole pair's damping ratio ``pd_damping``; the continuous pole pair's natural frequency is
  found by bisection so that the *sampled-data* loop (filter and hold included) settles in
  exactly the specified time; then ``b kp - a = wc**2`` and ``b kD = 2 zeta wc``.
* Reference model: ``omega_n = 4.5`` rad/s, ``zeta = 0.89`` (section 4).
* TDC error poles at ``tdc_fd_error_poles`` / ``tdc_rate_error_poles`` (rad/s) for the
  true-acceleration estimates: ``k2 = a_m2 + p1 + p2``, ``k1 = a_m1 - p1 p2`` (error
  dynamics of ``paper/NOTES.md`` item 6); the paper's literal estimate has its own
  third-order placement (``tdc_error_poles``).
* Observer pole at ``observer_pole`` (rad/s): ``K = -observer_pole - a_m2``.
* The time-delay-estimation pole ``tde_pole`` (rad/s) of the true-acceleration variants:
  ``B_bar = b / (1 - exp(tde_pole Ts))`` (:func:`tde_input_gain`). The paper's literal TDC
  keeps ``B_bar = b``, which its spring cancellation needs.
* The finite-difference filters' bandwidths, and TDC's known dynamics ``a_f = a`` (the
  linearization: see :mod:`maglevkit.control.tdc`).
* Start-up: TDC's first delayed command ``u_start`` is the equilibrium current at the rest
  gap for a rig (:func:`rig_design`), the least current that lifts the magnet.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from collections.abc import Iterable
from typing import Any

import control
import numpy as np
from numba import njit

from maglevkit.control import cache, designed
from maglevkit.control.base import Controller
from maglevkit.control.pd import PD, ModelFollowingPD
from maglevkit.control.reference import coefficients
from maglevkit.control.specs import MARGIN_FLOOR, MarginFloor, Margins, Specs
from maglevkit.control.tdc import TDC
from maglevkit.errors import MaglevError
from maglevkit.validate import finite, integer, positive


def plant_statespace(a: float, b: float) -> control.StateSpace:
    """The continuous linear plant ``[dz, dz']`` from ``di`` (A) to ``dz`` (m)."""
    return control.ss([[0.0, 1.0], [a, 0.0]], [[0.0], [b]], [[1.0, 0.0]], [[0.0]])


def controller_statespace(
    controller: Controller, run: int = 0, about: tuple | None = None
) -> control.StateSpace:
    """The exact discrete model of one run of a controller, limits lifted; or, for a
    nonlinear law, its linearization ``about`` an operating point.

    Parameters
    ----------
    controller : Controller
        Any controller of this package (its kernel is affine in ``s``, ``y``, ``r``).
    run : int
        Which row of the parameter matrix to use.
    about : (state (n_s,), y m, r m), optional
        For a law that is not affine (a gain schedule, an inverted force law, a boundary
        layer): the operating point to linearize about, by central differences of
        :data:`LINEARIZATION_STEP` (relative, at least that absolute) on each input.

    Returns
    -------
    control.StateSpace
        Discrete (``dt = Ts``), states = the controller's state columns, inputs ``[y, r]``
        (m), output ``u`` (A), in deviations from the kernel's value at zero state and input
        (or at ``about``).
    """
    p = controller.params[min(run, controller.batch_size - 1)].copy()
    lo, hi = controller.limit_columns
    p[lo], p[hi] = -math.inf, math.inf
    kernel = type(controller).kernel
    n = len(controller.state_names)

    def evaluate(s0: np.ndarray, y: float, r: float) -> tuple[np.ndarray, float]:
        s = s0.copy()
        u = kernel(p, s, y, r)
        return s, u

    if about is not None:
        return _central_statespace(evaluate, about, n, controller.sample_time)
    s_base, u_base = evaluate(np.zeros(n), 0.0, 0.0)
    A, B = np.zeros((n, n)), np.zeros((n, 2))
    C, D = np.zeros((1, n)), np.zeros((1, 2))
    for j in range(n):
        s1, u1 = evaluate(np.eye(n)[j], 0.0, 0.0)
        A[:, j], C[0, j] = s1 - s_base, u1 - u_base
    for j, (y, r) in enumerate(((1.0, 0.0), (0.0, 1.0))):
        s1, u1 = evaluate(np.zeros(n), y, r)
        B[:, j], D[0, j] = s1 - s_base, u1 - u_base
    return control.ss(A, B, C, D, controller.sample_time)


#: The relative step of :func:`controller_statespace`'s central differences.
LINEARIZATION_STEP = 1e-7


def _central_statespace(evaluate, about: tuple, n: int, ts: float) -> control.StateSpace:
    """The central-difference linearization of ``evaluate(s, y, r) -> (s', u)`` at ``about``."""
    s0, y0, r0 = np.asarray(about[0], dtype=float), float(about[1]), float(about[2])
    point = np.concatenate([s0, [y0, r0]])
    jac = np.zeros((n + 1, n + 2))
    for j in range(n + 2):
        h = LINEARIZATION_STEP * max(1.0, abs(point[j]))
        sides = []
        for sign in (1.0, -1.0):
            x = point.copy()
            x[j] += sign * h
            s1, u1 = evaluate(x[:n], x[n], x[n + 1])
            sides.append(np.append(s1, u1))
        jac[:, j] = (sides[0] - sides[1]) / (2.0 * h)
    return control.ss(jac[:n, :n], jac[:n, n:], jac[n:, :n], jac[n:, n:], ts)


def sampled_plant(a: float, b: float, sample_time: float, delay: int = 0) -> control.StateSpace:
    """The ZOH-sampled linear plant behind ``delay`` samples of computation delay.

    States ``[dz, dz', u(k-1), ..., u(k-delay)]`` (m, m/s, A); input the command ``u`` (A),
    output ``dz`` (m). ``delay`` is the rig's ``delay_samples``: the command computed at
    sample k reaches the amplifier at sample k + delay.
    """
    plant = control.sample_system(plant_statespace(a, b), sample_time, method="zoh")
    if delay == 0:
        return plant
    shift = control.ss(
        np.eye(delay, k=-1),
        np.eye(delay, 1),
        np.eye(1, delay, delay - 1),
        np.zeros((1, 1)),
        sample_time,
    )
    return control.series(shift, plant)


def closed_loop(
    controller: Controller, a: float, b: float, delay: int = 0, about: tuple | None = None
) -> control.StateSpace:
    """The discrete closed loop of a controller and the ZOH-sampled plant, ``r`` -> ``dz``.

    States ``[plant states of :func:`sampled_plant`..., controller state...]``; both signals
    in m, deviations from ``z0``; ``delay`` samples of computation delay; ``about`` as in
    :func:`controller_statespace`.
    """
    ts = controller.sample_time
    plant = sampled_plant(a, b, ts, delay)
    k = controller_statespace(controller, about=about)
    Ap, Bp, Cp = plant.A, plant.B, plant.C
    Dy, Dr = k.D[:, :1], k.D[:, 1:]
    A = np.block([[Ap + Bp @ Dy @ Cp, Bp @ k.C], [k.B[:, :1] @ Cp, k.A]])
    B = np.vstack([Bp @ Dr, k.B[:, 1:]])
    C = np.hstack([Cp, np.zeros((1, k.nstates))])
    return control.ss(A, B, C, np.zeros((1, 1)), ts)


def loop_transfer(
    controller: Controller, a: float, b: float, delay: int = 0, about: tuple | None = None
) -> control.StateSpace:
    """The loop broken at the plant input: ``L = -K_y P``, discrete (negative feedback)."""
    ts = controller.sample_time
    plant = sampled_plant(a, b, ts, delay)
    k = controller_statespace(controller, about=about)
    k_y = control.ss(k.A, k.B[:, :1], -k.C, -k.D[:, :1], ts)
    return control.series(plant, k_y)


#: The most samples over which a designed step response is judged (memory stays bounded).
_MAX_HORIZON_SAMPLES = 1e6


@njit(cache=True)
def _step_samples(A, B, C, n):
    """The first ``n`` samples of the unit-step response of ``x+ = A x + B``, ``y = C x``
    from rest (states (k,), scalar input and output), by the recurrence
    ``scipy.signal.dlsim`` evaluates (python-control's ``step_response``), compiled."""
    k = A.shape[0]
    x = np.zeros(k)
    nxt = np.empty(k)
    y = np.empty(n)
    for j in range(n):
        acc = 0.0
        for c in range(k):
            acc += C[c] * x[c]
        y[j] = acc
        for r in range(k):
            acc = B[r]
            for c in range(k):
                acc += A[r, c] * x[c]
            nxt[r] = acc
        x, nxt = nxt, x
    return y


def _settling_time(
    controller: Controller, a: float, b: float, horizon: float, delay: int = 0
) -> float:
    """The 2 % settling time (s) of the sampled-data loop's step response.

    ``inf`` when the loop is unstable or the response has not settled within ``horizon`` s.
    """
    samples = horizon / controller.sample_time
    if samples > _MAX_HORIZON_SAMPLES:
        raise MaglevError(
            f"pd_settling_time: its step response, judged over {horizon:g} s at the rig's "
            f"sample_time {controller.sample_time:g} s, is {samples:.3g} samples, more than "
            f"{_MAX_HORIZON_SAMPLES:.0e}; ask for a settling time below "
            f"{_MAX_HORIZON_SAMPLES * controller.sample_time / 10:g} s or sample more slowly"
        )
    loop = closed_loop(controller, a, b, delay)
    if np.max(np.abs(loop.poles())) >= 1.0:
        return math.inf
    t = np.arange(0.0, horizon, controller.sample_time)
    y = _step_samples(*(np.ascontiguousarray(m) for m in (loop.A, loop.B[:, 0], loop.C[0])), t.size)
    try:
        info = control.step_info(y, T=t, yfinal=loop.dcgain(), SettlingTimeThreshold=0.02)
    except IndexError:  # step_info finds no rise within the horizon
        return math.inf
    settled = float(info["SettlingTime"])
    return settled if settled < 0.9 * horizon else math.inf


def pd_gains(
    a: float, b: float, sample_time: float, specs: Specs = Specs(), delay: int = 0
) -> dict[str, float]:
    """PD gains meeting the settling-time spec on the sampled-data linear loop.

    Parameters
    ----------
    a : float
        ``K_z / m``, 1/s^2 (> 0: the open-loop plant is unstable).
    b : float
        ``K_i / m``, m/(s^2 A).
    sample_time : float
        Ts, s.
    specs : Specs
        ``pd_settling_time``, ``pd_damping``, ``derivative_bandwidth`` are used.
    delay : int
        Samples of computation delay in the loop (the rig's ``delay_samples``).

    Returns
    -------
    dict
        ``kp`` (A/m), ``kD`` (A s/m), ``omega_c`` (rad/s, the continuous pair's natural
        frequency found by bisection), ``settling_time`` (s, achieved).
    """
    a, b = positive("a", a), positive("b", b)
    zeta = specs.pd_damping

    def gains(wc: float) -> tuple[float, float]:
        return (a + wc**2) / b, 2.0 * zeta * wc / b

    def settling(wc: float) -> float:
        kp, kd = gains(wc)
        pd = PD(
            sample_time,
            i0=0.0,
            kp=kp,
            kD=kd,
            derivative_bandwidth=specs.derivative_bandwidth,
            u_max=math.inf,
            u_min=-1.0,
        )
        return _settling_time(pd, a, b, 10.0 * specs.pd_settling_time, delay)

    # Scan up from a slow pair for the first one that meets the spec, then bisect.
    grid = np.geomspace(1.0, 0.5 / sample_time, 25)
    meets = [settling(wc) <= specs.pd_settling_time for wc in grid]
    if not any(meets) or meets[0]:
        raise MaglevError(
            f"pd_settling_time must be reachable by a PD on this plant at Ts = "
            f"{sample_time:g} s; got {specs.pd_settling_time:g} s"
        )
    first = meets.index(True)
    lo, hi = grid[first - 1], grid[first]
    for _ in range(25):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if settling(mid) > specs.pd_settling_time else (lo, mid)
    kp, kd = gains(hi)
    return {"kp": kp, "kD": kd, "omega_c": hi, "settling_time": settling(hi)}


def tdc_gains(
    a_m1: float, a_m2: float, poles: tuple[float, float], estimator: str, sample_time: float
) -> dict[str, float]:
    """``k1`` (1/s^2) and ``k2`` (1/s) placing TDC's error poles (rad/s).

    ``estimator="difference"`` or ``"observer-rate"`` (true acceleration estimates):
    ``(s - p1)(s - p2) = s^2 + (a_m2 - k2) s + (a_m1 - k1)``.
    ``estimator="observer"``: the third-order error polynomial of :class:`Specs` with the
    third pole at ``-(a_m2 + p1 + p2)``, which must be stable.
    """
    p1, p2 = poles
    if estimator != "observer":
        return {"k1": a_m1 - p1 * p2, "k2": a_m2 + p1 + p2}
    p3 = -(a_m2 + p1 + p2)
    if not p3 < 0:
        raise MaglevError(
            f"tdc_error_poles must sum to more than -a_m2 = {-a_m2:g} rad/s so that the third "
            f"error pole -(a_m2 + p1 + p2) is stable; got {poles!r}"
        )
    c = np.poly([p1, p2, p3]).real
    return {"k1": -c[3] * sample_time, "k2": (a_m1 - c[2]) * sample_time}


def tde_input_gain(b: float, pole: float, sample_time: float) -> float:
    """``B_bar`` (m/(s^2 A)) that puts the time-delay-estimation error at ``pole`` (rad/s).

    With an acceleration estimate that responds to ``u`` within a sample, the error of the
    estimate of ``h + d`` obeys ``E(k) = (1 - b/B_bar) E(k-1)``; ``B_bar = b / (1 - exp(pole
    Ts))`` makes that factor ``exp(pole Ts)``.
    """
    return b / (1.0 - math.exp(pole * sample_time))


def _stable_with_gain(loop: control.StateSpace, gain: float) -> bool:
    """Whether the unit negative feedback of ``gain * loop`` is stable."""
    closed = control.feedback(gain * loop, 1)
    return bool(np.max(np.abs(closed.poles())) < 1.0)


def _gain_limit(loop: control.StateSpace, inside: float, outside: float) -> float:
    """Bisect (geometrically) the stability boundary between two loop-gain factors."""
    for _ in range(40):
        mid = math.sqrt(inside * outside)
        inside, outside = (mid, outside) if _stable_with_gain(loop, mid) else (inside, mid)
    return inside


def margins(loop: control.StateSpace) -> Margins:
    """The :class:`Margins` of a discrete loop whose unit negative feedback is stable.

    The gain margins are found by scaling the loop and checking the closed-loop poles
    (exact for an open-loop-unstable plant, whose lower margin sits at 0 rad/s); the phase
    margin is ``control.stability_margins``' smallest.
    """
    big, small = 1e6, 1e-6
    upper = math.inf if _stable_with_gain(loop, big) else _gain_limit(loop, 1.0, big)
    lower = 0.0 if _stable_with_gain(loop, small) else _gain_limit(loop, 1.0, small)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # its fallback to the 'frd' method
        _gm, pm, _sm, _wpc, wgc, _wms = control.stability_margins(loop, returnall=True)
    pm = np.atleast_1d(np.asarray(pm, dtype=float))
    wgc = np.atleast_1d(np.asarray(wgc, dtype=float))
    k = int(np.argmin(np.abs(pm))) if pm.size else -1
    return Margins(
        gain_upper=upper,
        gain_lower=lower,
        phase=float(pm[k]) if pm.size else math.inf,
        crossover=float(wgc[k]) if pm.size else math.nan,
    )


@dataclasses.dataclass(frozen=True)
class LoopReport:
    """One controller's design: its gains and the analysis of its sampled-data loop.

    Attributes
    ----------
    controller : Controller
        The controller built with the designed gains.
    sources : dict of str to str
        Where each of its parameters came from: the :class:`Specs` fields or the fact of
        the rig that fixed it (for a controller file's comments and a C export's).
    poles_z : numpy.ndarray (N,) complex
        Closed-loop poles of the sampled-data linear loop (z plane).
    poles_s : numpy.ndarray (N,) complex
        The same as ``log(z) / Ts``, rad/s.
    stable : bool
        All ``|z| < 1``.
    a, b : float
        The linearization the loop is analysed on, 1/s^2 and m/(s^2 A).
    delay : int
        Samples of computation delay in the loop.
    about : (state, y, r) or None
        The operating point a nonlinear law was linearized about
        (:func:`controller_statespace`); ``None`` for an affine law.
    """

    controller: Controller
    sources: dict[str, str]
    poles_z: np.ndarray
    poles_s: np.ndarray
    stable: bool
    a: float
    b: float
    delay: int
    about: tuple | None = None

    @functools.cached_property
    def margins(self) -> Margins:
        """The :class:`Margins` at the plant input, computed on first use (most of a
        design's time: a simulation needs only the gains), or read from
        :mod:`maglevkit.control.cache` when it is on."""
        c = self.controller
        about = None if self.about is None else tuple(
            np.asarray(v, dtype=float).tobytes().hex() for v in self.about
        )
        inputs = (type(c).__qualname__, c.params.tobytes().hex(), c.sample_time,
                  self.a, self.b, self.delay, about)
        return cache.memo(
            "margins", inputs, lambda: margins(loop_transfer(c, self.a, self.b, self.delay,
                                                             self.about))
        )

    def warnings(self, floor: MarginFloor = MARGIN_FLOOR) -> list[str]:
        """Why this loop is not robust: unstable, or each margin below ``floor``; empty if
        neither."""
        if not self.stable:
            return ["the linear closed loop is unstable"]
        return floor.shortfalls(self.margins)

    @property
    def gains(self) -> dict[str, tuple[float, str]]:
        """Each numeric parameter of the controller with its declared unit, in law order."""
        values = self.controller.parameters()
        return {
            p.name: (values[p.name], p.unit)
            for p in type(self.controller).law.params
            if not p.is_choice
        }


@dataclasses.dataclass(frozen=True)
class LoopResponse:
    """One loop's frequency response and its closed loop's poles and zeros.

    Attributes
    ----------
    omega : ndarray (n,)
        Frequencies, rad/s, up to the Nyquist rate pi / Ts.
    magnitude_db, phase_deg : ndarray (n,)
        |L(e^{j omega Ts})| in dB and its phase in degrees (unwrapped), of the loop broken at
        the plant input (:func:`loop_transfer`).
    poles, zeros : ndarray of complex
        The discrete closed loop's poles and zeros (z plane, r -> dz).
    """

    omega: np.ndarray
    magnitude_db: np.ndarray
    phase_deg: np.ndarray
    poles: np.ndarray
    zeros: np.ndarray


@dataclasses.dataclass(frozen=True)
class Design:
    """The full design: operating point, specs, and one :class:`LoopReport` per controller."""

    z0: float
    i0: float
    a: float
    b: float
    sample_time: float
    specs: Specs
    loops: dict[str, LoopReport]
    delay_samples: int = 0
    unavailable: dict[str, str] = dataclasses.field(default_factory=dict)

    def response(self, name: str, points: int = 400) -> LoopResponse:
        """The frequency response of loop ``name`` broken at the plant input, and its closed
        loop's poles and zeros (:class:`LoopResponse`), from 0.1 rad/s to the Nyquist rate."""
        ctrl, about = self.loops[name].controller, self.loops[name].about
        loop = loop_transfer(ctrl, self.a, self.b, self.delay_samples, about)
        nyquist = math.pi / self.sample_time
        omega = np.geomspace(0.1, 0.999 * nyquist, points)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            resp = control.frequency_response(loop, omega)
        h = np.asarray(resp.complex).ravel()
        closed = closed_loop(ctrl, self.a, self.b, self.delay_samples, about)
        return LoopResponse(
            omega,
            20.0 * np.log10(np.abs(h)),
            np.degrees(np.unwrap(np.angle(h))),
            np.asarray(closed.poles(), dtype=complex),
            np.asarray(closed.zeros(), dtype=complex),
        )

    @property
    def open_loop_pole(self) -> float:
        """The plant's unstable pole ``+sqrt(a)``, rad/s."""
        return math.sqrt(self.a)

    def controllers(self) -> dict[str, Controller]:
        """The designed controllers by name: ``pd``, ``mpd``, ``tdc``, ``tdc-fd``,
        ``tdc-obs-rate``."""
        return {name: loop.controller.copy() for name, loop in self.loops.items()}

    def with_controllers(self, fixed: Iterable[Controller], source: str) -> Design:
        """This design with the loop of each controller in ``fixed`` (by its name) replaced by
        that controller's, analysed on the same linearization; ``source`` says where every
        one of its parameters came from (a controller file)."""
        loops = dict(self.loops)
        for c in fixed:
            sources = {p.name: source for p in type(c).law.params}
            about = loops[c.name].about if c.name in loops else None
            loops[c.name] = loop_report(c, sources, self.a, self.b, self.delay_samples, about)
        return dataclasses.replace(self, loops=loops)


def loop_report(
    controller: Controller, sources: dict[str, str], a: float, b: float, delay: int,
    about: tuple | None = None,
) -> LoopReport:
    """The :class:`LoopReport` of ``controller`` on the linearization ``a``, ``b`` (``about``:
    :func:`controller_statespace`); ``sources`` says where each parameter came from."""
    pz = np.sort_complex(closed_loop(controller, a, b, delay, about).poles().astype(complex))
    nonzero = np.abs(pz) > 0.0
    ps = np.full(pz.shape, -np.inf + 0j)  # z = 0: a deadbeat state (a stored past sample)
    ps[nonzero] = np.log(pz[nonzero]) / controller.sample_time
    return LoopReport(
        controller, sources, pz, ps, bool(np.all(np.abs(pz) < 1.0)), a, b, delay, about
    )


def design(
    z0: float,
    i0: float,
    a: float,
    b: float,
    sample_time: float,
    u_max: float,
    specs: Specs = Specs(),
    u_min: float = 0.0,
    u_start: float | None = None,
    delay_samples: int = 0,
) -> Design:
    """Design every controller for the linearization at ``z0``.

    Parameters
    ----------
    z0 : float
        Operating point, m.
    i0 : float
        Equilibrium current at ``z0``, A.
    a : float
        ``K_z / m``, 1/s^2.
    b : float
        ``K_i / m``, m/(s^2 A).
    sample_time : float
        Ts, s.
    u_max, u_min : float
        Command limits, A.
    specs : Specs
        The specifications.
    u_start : float, optional
        TDC's delayed command at the first update, A; default ``i0`` (a loop that starts at
        ``z0``). :func:`rig_design` passes the equilibrium current at the rest gap.
    delay_samples : int
        Samples of computation delay in the loop (the rig's ``delay_samples``); the gains,
        poles and margins are those of the loop with it.

    Returns
    -------
    Design
    """
    z0, i0 = finite("z0", z0), finite("i0", i0)
    a, b, ts = positive("a", a), positive("b", b), positive("sample_time", sample_time)
    delay = integer("delay_samples", delay_samples, minimum=0)
    pd = pd_gains(a, b, ts, specs, delay)
    (a_m1,), (a_m2,), _ = coefficients(specs.omega_n, specs.zeta)
    common = {
        "i0": i0,
        "kp": pd["kp"],
        "kD": pd["kD"],
        "derivative_bandwidth": specs.derivative_bandwidth,
        "u_max": u_max,
        "u_min": u_min,
    }
    start_source = (
        "i0 (a loop that starts at z0)" if u_start is None
        else "the equilibrium current at the rest gap (rig_design)"
    )
    u_start = i0 if u_start is None else finite("u_start", u_start)
    pd_sources = {
        "i0": "the equilibrium current at z0",
        "kp": "pd_settling_time, pd_damping (on the sampled loop, with derivative_bandwidth)",
        "kD": "pd_settling_time, pd_damping (on the sampled loop, with derivative_bandwidth)",
        "derivative_bandwidth": "derivative_bandwidth",
        "u_max": "the rig's amplifier limits",
        "u_min": "the rig's amplifier limits",
    }
    model_sources = {"omega_n": "omega_n", "zeta": "zeta"}
    loops = {
        "pd": loop_report(PD(ts, **common), pd_sources, a, b, delay),
        "mpd": loop_report(
            ModelFollowingPD(ts, **common, omega_n=specs.omega_n, zeta=specs.zeta),
            {**pd_sources, **model_sources},
            a,
            b,
            delay,
        ),
    }
    for name, estimator, poles, observer_pole in (
        ("tdc", "observer", "tdc_error_poles", "observer_pole"),
        ("tdc-fd", "difference", "tdc_fd_error_poles", "observer_pole"),
        ("tdc-obs-rate", "observer-rate", "tdc_rate_error_poles", "tdc_rate_observer_pole"),
    ):
        observer_gain = -getattr(specs, observer_pole) - a_m2
        k = tdc_gains(a_m1, a_m2, getattr(specs, poles), estimator, ts)
        literal = estimator == "observer"
        b_bar = b if literal else tde_input_gain(b, specs.tde_pole, ts)
        tdc = TDC(
            ts,
            k1=k["k1"],
            k2=k["k2"],
            b_bar=b_bar,
            a_f=a,
            observer_gain=observer_gain,
            filter_bandwidth=specs.difference_bandwidth,
            u_start=u_start,
            u_max=u_max,
            u_min=u_min,
            omega_n=specs.omega_n,
            zeta=specs.zeta,
            estimator=estimator,
        )
        sources = {
            "k1": f"{poles}, omega_n, zeta",
            "k2": f"{poles}, omega_n, zeta",
            "b_bar": "the linearization at z0 (K_i / m)"
            if literal else "tde_pole and the linearization at z0 (K_i / m)",
            "a_f": "the linearization at z0 (K_z / m)",
            "observer_gain": f"{observer_pole}, omega_n, zeta",
            "filter_bandwidth": "difference_bandwidth",
            "u_start": start_source,
            "u_max": "the rig's amplifier limits",
            "u_min": "the rig's amplifier limits",
            **model_sources,
            "estimator": f"the {name} variant",
        }
        loops[name] = loop_report(tdc, sources, a, b, delay)
    return Design(z0, i0, a, b, ts, specs, loops, delay)


def max_current(rig: Any) -> float:
    """The rig's largest steady coil current, A: the controllers' ``u_max``
    (:attr:`~maglevkit.plant.Rig.current_range`; ``inf`` without output limits)."""
    return float(rig.current_range[1])


def min_current(rig: Any) -> float:
    """The rig's smallest steady coil current, A: the controllers' ``u_min``: 0 for a
    unipolar driver, negative for a bipolar one, 0 when the amplifier does not saturate."""
    low = float(rig.current_range[0])
    return 0.0 if not math.isfinite(low) else low


def rig_design(rig: Any, z0: float | None = None, specs: Specs = Specs()) -> Design:
    """:func:`design` for ``rig.linearize(z0)`` at ``rig.sample_time``, limits from the rig.

    ``z0`` (m) defaults to the rig's ``design_z0`` (1 mm on the paper's rig).

    TDC starts from ``u_start = rig.equilibrium_current(rig.stops.z_min)``: the current
    that holds the magnet's weight at the rest gap, i.e. the least lifting current of the
    paper's lift-off experiment (0.357 A at the 5 mm gap of the paper rig). TDC changes its
    command by increments, so starting below it (``i0`` = 0.304 A at 1 mm) leaves the
    magnet on the support until the increments have made up the difference.

    With :func:`maglevkit.control.cache.enable` (the ``maglev`` command), a design of the
    same inputs by the same code is read from disk instead of computed.
    """
    z0 = rig.design_z0 if z0 is None else positive("z0", z0)
    return cache.memo("design", designed.inputs(rig, z0, specs),
                      lambda: _rig_design(rig, z0, specs))


def _rig_design(rig: Any, z0: float, specs: Specs) -> Design:
    lin = rig.linearize(z0)
    return design(
        lin.z0,
        lin.i0,
        lin.a,
        lin.b,
        rig.sample_time,
        max_current(rig),
        specs,
        u_min=min_current(rig),
        u_start=float(rig.equilibrium_current(rig.stops.z_min)),
        delay_samples=rig.delay_samples,
    )


def default_controllers(
    rig: Any, z0: float | None = None, specs: Specs = Specs()
) -> dict[str, Controller]:
    """The designed controllers for a rig: ``pd``, ``mpd``, ``tdc``, ``tdc-fd``,
    ``tdc-obs-rate``.

    Parameters
    ----------
    rig : maglevkit.plant.Rig
        Its linearization at ``z0``, sampling time and amplifier limits are used.
    z0 : float, optional
        Design operating point, m; default the rig's ``design_z0``.
    specs : Specs
        The specifications.
    """
    return designed.kept(rig, z0, specs, lambda: rig_design(rig, z0, specs).controllers())
