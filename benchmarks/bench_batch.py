"""The 1,000-run batch of 10 s runs: the engine against a JAX peer of the same loop.

Run: ``python benchmarks/bench_batch.py [--runs N] [--repeats K]``. JAX is not a dependency
of maglevkit; install it in the same environment first: ``pip install jax``.

The batch is the paper's rig (Hall sensor, 12-bit A/D and D/A, voltage amplifier with the
coil's inductance, noise) under the designed PD, set-points 0.6-2.6 mm, one seed per run,
keeping z and u every 10th sample, as in ``bench_engine.py``. The peer is the engine's loop
for this configuration written in ``jax.numpy`` with the same operations in the same
order: ``jit(pmap(vmap(lax.scan)))``, the runs split over the two cores as two XLA host
devices. It is fed the engine's packed vectors and noise; the divisors stay arrays
(arguments, not constants) and XLA is capped at AVX (``--xla_cpu_max_isa=AVX``: no FMA),
so that it does the engine's arithmetic. The script prints both median wall and CPU
times, the run-samples per second and the ratios, checks the peer's z against the
engine's, and counts the packed divisions in the engine's compiled loop (its loop over
runs is vectorized when they are there).

Stated tolerance: :data:`TOLERANCE` on every sample of every run. A run that never lifts
off agrees bit for bit; from lift-off on, XLA's code differs in the last bits of the tiny
first heights (1e-22 m), and the quantizing A/D turns such a difference, once it flips a
code, into a separation of a few codes' worth of position (3.3 um per code).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault(
    "XLA_FLAGS", "--xla_force_host_platform_device_count=2 --xla_cpu_max_isa=AVX"
)

import numpy as np  # noqa: E402

from maglevkit.control.design import default_controllers  # noqa: E402
from maglevkit.plant import kernels  # noqa: E402
from maglevkit.plant.rig import Rig  # noqa: E402
from maglevkit.sim import Save, Scenario, engine, simulate  # noqa: E402

DURATION = 10.0
EVERY = 10
#: The largest difference allowed between the peer's z and the engine's, m.
TOLERANCE = 50e-6
BUDGET_MB = 4096


def jax_peer(rig: Rig, pd, n_t: int, k_start: int, substeps: int = 4):
    """``run(setpoints (d, m), noise (d, m, n_t), vectors) -> z (d, m, n_t)`` on d devices."""
    import jax  # not a dependency of maglevkit: see the module docstring
    import jax.numpy as jnp

    jax.config.update("jax_enable_x64", True)

    def quantize(v, lo, hi, levels):
        step = (hi - lo) / levels
        k = jnp.clip(jnp.floor((v - lo) / step + 0.5), 0.0, levels - 1.0)
        return lo + k * ((hi - lo) / levels)

    def measure(sp, z, i, noise, u):
        d = sp[13] + z
        dh = d + sp[12]
        r2 = sp[11] * sp[11]
        b = sp[10] * (dh / jnp.sqrt(dh * dh + r2) - d / jnp.sqrt(d * d + r2))
        v = jnp.clip(sp[15] + sp[16] * (b + sp[14] * i), sp[17], sp[18]) + noise
        x = quantize(v, sp[2], sp[3], sp[4]) - sp[9] * u
        return sp[5] + x * (sp[6] + x * (sp[7] + x * sp[8]))

    def derivs(pp, z, v, i, q):
        gap = pp[10] - z
        den = pp[12] + pp[13] * gap + pp[14] * gap * gap
        phi = pp[11] / den
        dv = (i * phi + 0.0) / (pp[0] + 0.0) - pp[1]
        a = pp[5]
        added = pp[4] * a / (a + gap)
        emf = (i * (added / (a + gap)) + pp[6] * phi) * v
        return v, dv, (q - pp[2] * i - emf) / (pp[3] + added)

    def run_one(setpoint, noise, sp, ap, pp, pk, h, h6):
        def sample(carry, xs):
            z, v, i, u, y_prev, v_hat = carry
            noise_j, j = xs
            y = measure(sp, z, i, noise_j, u) + 0.0
            on = j >= k_start
            r = jnp.where(on, setpoint, 0.0)
            vh = pk[3] * v_hat + (1.0 - pk[3]) * (y - y_prev) * pk[4]
            u_on = jnp.clip(pk[0] + pk[1] * (r - y) + pk[2] * (0.0 - vh), pk[5], pk[6])
            u = jnp.where(on, u_on, 0.0)
            y_prev, v_hat = jnp.where(on, y, y_prev), jnp.where(on, vh, v_hat)
            q = jnp.clip(ap[6] * quantize(u * ap[1], ap[3], ap[4], ap[5]), ap[8], ap[9])
            z0 = z
            for _ in range(substeps):
                d1 = derivs(pp, z, v, i, q)
                d2 = derivs(pp, *(x + 0.5 * h * d for x, d in zip((z, v, i), d1, strict=True)), q)
                d3 = derivs(pp, *(x + 0.5 * h * d for x, d in zip((z, v, i), d2, strict=True)), q)
                d4 = derivs(pp, *(x + h * d for x, d in zip((z, v, i), d3, strict=True)), q)
                z, v, i = (x + h6 * (a + 2.0 * b + 2.0 * c + e)
                           for x, a, b, c, e in zip((z, v, i), d1, d2, d3, d4, strict=True))
                low, high = z <= sp_stops[0], z >= sp_stops[1]
                v = jnp.where(low, jnp.maximum(v, 0.0), jnp.where(high, jnp.minimum(v, 0.0), v))
                z = jnp.clip(z, sp_stops[0], sp_stops[1])
            return (z, v, i, u, y_prev, v_hat), z0

        start = (rig.stops.z_min, 0.0, 0.0, 0.0, y0, 0.0)
        _, zs = jax.lax.scan(sample, tuple(jnp.float64(x) for x in start),
                             (noise, jnp.arange(n_t)))
        return zs

    sp_stops = (rig.stops.z_min, rig.stops.z_max)
    y0 = float(kernels.measure(rig.sensor_params(), rig.stops.z_min, 0.0, 0.0, 0.0))
    runs = jax.vmap(run_one, in_axes=(0, 0) + (None,) * 6)
    shared = (rig.sensor_params(), rig.actuator_params(), rig.plant_params(), pd.params[0])
    ts = rig.sample_time
    h = ts / substeps
    consts = tuple(np.asarray(x, dtype=float) for x in (*shared, h, h / 6.0))
    sharded = jax.pmap(runs, in_axes=(0, 0) + (None,) * 6)

    def run(setpoints, noise):
        return np.asarray(sharded(setpoints, noise, *consts))

    return run, jax.local_device_count()


def packed_divisions(rig: Rig, pd) -> tuple[int, int]:
    """Packed (``vdivpd``) and scalar (``vdivsd``) divisions in the engine's compiled loop for
    this rig and controller: recompiled here, as Numba shows no code loaded from its cache."""
    from numba import njit

    loop = engine.compiled_loop(type(pd).kernel, rig.plant_params())
    fresh = njit(nogil=True, error_model="numpy")(loop.py_func)
    fresh.compile(loop.signatures[0])
    lines = fresh.inspect_asm(loop.signatures[0]).splitlines()
    return (sum("vdivpd" in line and "ymm" in line for line in lines),
            sum("vdivsd" in line for line in lines))


def median_times(fn, repeats: int) -> tuple[float, float]:
    """Median wall time and median CPU time of the process (all threads) of ``fn()``, s."""
    walls, cpus = [], []
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    rig = Rig.paper()
    pd = default_controllers(rig)["pd"]
    n = args.runs
    many = Scenario(duration=DURATION, setpoint=np.linspace(0.6e-3, 2.6e-3, n), seed=np.arange(n))
    keep = Save(channels=("z", "u"), every=EVERY)
    full = simulate(rig, pd, many, save=Save(channels=("z",)), memory_budget=BUDGET_MB)
    engine, engine_cpu = median_times(
        lambda: simulate(rig, pd, many, save=keep, memory_budget=BUDGET_MB), args.repeats)
    packed, scalar = packed_divisions(rig, pd)
    print(f"the engine's compiled loop: {packed} packed divisions on 4 runs (vdivpd ymm), "
          f"{scalar} scalar (vdivsd)")
    n_t = full.z.shape[1]
    samples = n * (n_t - 1)
    print(f"load average: {os.getloadavg()[0]:.1f} (2 cores)")
    print(f"engine: {n} runs x {DURATION:g} s in {engine:.2f} s (median of {args.repeats}), "
          f"{samples / engine / 1e6:.1f} M run-samples/s; CPU {engine_cpu:.2f} s")
    try:
        run, devices = jax_peer(rig, pd, n_t, int(round(rig.control_start / rig.sample_time)))
    except ImportError:
        print("JAX is not installed (pip install jax): no peer timed")
        return
    noise = rig.sensor.noise_std * np.stack(
        [np.random.default_rng(int(s)).standard_normal(n_t) for s in many.seeds(n)])
    setpoints = np.asarray(many.setpoint, dtype=float).reshape(devices, -1)
    noise = noise.reshape(devices, n // devices, n_t)
    t0 = time.perf_counter()
    z_peer = run(setpoints, noise).reshape(n, n_t)
    compile_s = time.perf_counter() - t0
    peer, peer_cpu = median_times(lambda: run(setpoints, noise), args.repeats)
    print(f"JAX jit(pmap(vmap(lax.scan))) on {devices} host devices: {peer:.2f} s "
          f"(median of {args.repeats}; first call with compilation {compile_s:.1f} s), "
          f"{samples / peer / 1e6:.1f} M run-samples/s; CPU {peer_cpu:.2f} s")
    print(f"engine / JAX = {engine / peer:.2f} wall, {engine_cpu / peer_cpu:.2f} CPU "
          f"(target: <= 0.5, the engine 2x ahead)")
    same = np.all(z_peer == full.z, axis=1)
    worst = float(np.max(np.abs(z_peer - full.z)))
    verdict = "within" if worst <= TOLERANCE else "OUTSIDE"
    print(f"JAX z equals the engine's bit for bit on {int(same.sum())} of {n} runs; "
          f"largest difference {worst:.3g} m, {verdict} the stated {TOLERANCE:g} m")


if __name__ == "__main__":
    main()
