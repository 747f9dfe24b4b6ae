"""Open-loop replay of logged commands: what a rig model reads when it is driven as a log was.

A run log holds, per sample, the position the controller read and the current it
commanded. Driving a rig model with those commands from a known state gives the readings
the model predicts; their difference from the logged readings is the residual a grey-box
fit minimizes (:mod:`maglevkit.ident`). The plant is open-loop unstable, so the log is
cut into short segments, each replayed from its own initial state (multiple shooting).

The arithmetic is the simulator's (:mod:`maglevkit.sim.engine`): at sample ``j`` the
model reads, then the command of ``delay`` samples ago goes through the actuator chain and
is held over ``[t_j, t_j+1)`` while :func:`maglevkit.sim.stepper.advance` integrates. The
predicted reading is noise-free and not quantized (the A/D is left out), so it is a smooth
function of the rig's parameters.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from maglevkit.plant.kernels import actuate, calibrate, sensor_voltage
from maglevkit.plant.vectors import X
from maglevkit.sim.stepper import advance


@njit(cache=True)
def replay(sp, ap, pp, current_mode, z_lo, z_hi, ts, substeps, delay, u, starts, length, x0):
    """Predicted readings of segments of a log replayed open loop.

    Parameters
    ----------
    sp, ap, pp : ndarray
        The rig's packed sensor, actuator and plant vectors (the sensor's calibration and
        the actuator's volts per ampere those of the rig the log was run with).
    current_mode : bool
        True for a current source: the coil current is the amplifier output at each sample.
    z_lo, z_hi : float
        The stops, m.
    ts : float
        Sampling period, s.
    substeps : int
        RK4 steps per sample.
    delay : int
        Samples from a command to the coil (the rig's ``delay_samples``).
    u : ndarray (T,)
        The logged current commands, A, one per sample.
    starts : ndarray (S,) of int64
        First sample of each segment; ``starts[s] + length <= T`` and ``starts[s] > delay``
        (the reading at a sample uses the command before it: the feedthrough compensation).
    length : int
        Samples per segment.
    x0 : ndarray (S, 3)
        Each segment's state at its first sample, before it is read, one
        :data:`~maglevkit.plant.kernels.PLANT_STATE` row: position m, velocity m/s,
        current A (with a current source, the output of the sample before).

    Returns
    -------
    ndarray (S, length)
        The predicted readings, m.
    """
    n_seg = starts.size
    out = np.empty((n_seg, length))
    h = ts / substeps
    for s in range(n_seg):
        z = x0[s, X.z]
        v = x0[s, X.v]
        i = x0[s, X.i]
        for k in range(length):
            j = starts[s] + k
            out[s, k] = calibrate(sp, sensor_voltage(sp, z, i), u[j - 1])
            q = actuate(ap, u[j - delay])
            if current_mode:
                i = q
            z, v, i = advance(pp, z, v, i, q, 0.0, 0.0, h, substeps, z_lo, z_hi)
    return out
