"""The result of :func:`maglevkit.sim.simulate`: sampled channels, outcomes and metrics.

Channels (each (n, T'), SI units; T' is the number of saved samples):

======== ==========================================================================
``z``    true position, m (upward from the support)
``y``    measured position the controller read, m (spikes included)
``v``    velocity, m/s
``i``    coil current, A
``u``    current command computed by the controller at the sample, A (0 before control)
``q``    amplifier output actually applied over the interval: V (voltage mode) or A
``r``    reference (set-point command), m
``xm``   reference-model position, m (controllers with a reference model only)
``vm``   reference-model velocity, m/s (controllers with a reference model only)
======== ==========================================================================

All channels are recorded at the sample instants ``t_j``: ``z, v`` are the state at
``t_j``, ``y`` is read at ``t_j``, and ``i`` is the current just after the command of
sample j took effect (for a current source, ``i = q``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from maglevkit.atomic import atomic_path
from maglevkit.errors import MaglevError
from maglevkit.sim.metrics import METRIC_NAMES, Metrics
from maglevkit.validate import one_of

#: Every channel the engine can record, in storage order.
CHANNELS = ("z", "y", "v", "i", "u", "q", "r", "xm", "vm")

#: The possible outcomes of a run (definitions in ``docs/simulation.md``).
OUTCOMES = ("levitating", "fell", "hit_solenoid", "diverged", "saturated")

FORMATS = ("csv", "npz", "mat")

_SCALARS = ("sample_time", "control_start")


class Trajectory:
    """Sampled channels of n runs, their outcomes and their metrics.

    Parameters
    ----------
    time : ndarray (T',)
        Saved sample times, s.
    channels : dict of str to ndarray (n, T')
        Saved channels (module docstring); any subset of :data:`CHANNELS`.
    outcome : array_like of str (n,)
        One of :data:`OUTCOMES` per run.
    end_time : ndarray (n,)
        When the integration of each run stopped, s: the duration, or the sample at which
        the run diverged (its channels hold their last finite values from there on).
    metrics : Metrics
        Step-response metrics of each run at full resolution.
    sample_time : float
        The engine's sampling period Ts, s (saved samples may be decimated).
    control_start : float
        When control started, s.

    Notes
    -----
    ``traj[k]`` is run k as a trajectory of one run (channels (1, T')); slices and index
    arrays select several runs. Channels are attributes: ``traj.z``, ``traj.xm``, ...
    """

    def __init__(
        self,
        time: np.ndarray,
        channels: dict[str, np.ndarray],
        outcome: Any,
        end_time: np.ndarray,
        metrics: Metrics,
        sample_time: float,
        control_start: float,
    ) -> None:
        self.time = np.asarray(time, dtype=float)
        self.channels = {
            name: np.asarray(channels[name], dtype=float) for name in CHANNELS if name in channels
        }
        self.outcome = np.asarray(outcome, dtype="<U12")
        self.end_time = np.asarray(end_time, dtype=float)
        self.metrics = metrics
        self.sample_time = float(sample_time)
        self.control_start = float(control_start)

    def __len__(self) -> int:
        return self.outcome.size

    def __getattr__(self, name: str) -> np.ndarray:
        channels = self.__dict__.get("channels", {})
        if name in channels:
            return channels[name]
        if name in CHANNELS:
            raise AttributeError(f"channel {name!r} was not saved in this trajectory")
        raise AttributeError(name)

    def __getitem__(self, index) -> Trajectory:
        index = [index] if isinstance(index, (int, np.integer)) else index
        return Trajectory(
            self.time,
            {name: arr[index] for name, arr in self.channels.items()},
            self.outcome[index],
            self.end_time[index],
            self.metrics[index],
            self.sample_time,
            self.control_start,
        )

    def __repr__(self) -> str:
        counts = {o: int((self.outcome == o).sum()) for o in OUTCOMES if (self.outcome == o).any()}
        return (
            f"Trajectory(n={len(self)}, samples={self.time.size}, "
            f"channels={tuple(self.channels)}, outcomes={counts})"
        )

    # -- files ------------------------------------------------------------------------
    def _columns(self) -> dict[str, np.ndarray]:
        """Everything as named arrays, the common content of the three formats."""
        out = {"time": self.time, **self.channels}
        out["outcome"] = self.outcome
        out["end_time"] = self.end_time
        for name, values in self.metrics.as_dict().items():
            out[f"metric_{name}"] = values
        for name in _SCALARS:
            out[name] = np.array(getattr(self, name))
        return out

    def save(self, path: str | os.PathLike, format: str | None = None) -> Path:
        """Write the trajectory to ``path``, whole or not at all.

        Parameters
        ----------
        path : str or path-like
        format : {"csv", "npz", "mat"}, optional
            Default: from the suffix of ``path``.

            - ``npz``: one array per channel (n, T'), ``time``, ``outcome``, ``end_time``,
              ``metric_<name>``, ``sample_time``, ``control_start``.
            - ``mat``: the same variables, via :func:`scipy.io.savemat`.
            - ``csv``: ``# key: v1,v2,...`` comment lines for the per-run and scalar data,
              then a header ``time,z,...`` (one run) or ``time,z[0],z[1],...`` and one row
              per saved sample.

        Returns
        -------
        Path
        """
        path = Path(path)
        fmt = one_of("format", format or path.suffix.lstrip(".").lower(), FORMATS)
        columns = self._columns()
        with atomic_path(path) as tmp:
            if fmt == "npz":
                with open(tmp, "wb") as fh:
                    np.savez(fh, **columns)
            elif fmt == "mat":
                from scipy.io import savemat

                savemat(tmp, columns, do_compression=True)
            else:
                tmp.write_text(self._csv_text(columns), encoding="utf-8")
        return path

    def _csv_text(self, columns: dict[str, np.ndarray]) -> str:
        meta = [k for k in columns if k != "time" and k not in self.channels]
        lines = [f"# {k}: " + ",".join(_fmt(x) for x in np.atleast_1d(columns[k])) for k in meta]
        single = len(self) == 1
        header = ["time"] + [
            name if single else f"{name}[{k}]" for name in self.channels for k in range(len(self))
        ]
        data = np.column_stack([self.time, *(arr.T for arr in self.channels.values())])
        lines.append(",".join(header))
        lines += [",".join(_fmt(x) for x in row) for row in data]
        return "\n".join(lines) + "\n"

    @classmethod
    def load(cls, path: str | os.PathLike, format: str | None = None) -> Trajectory:
        """Read a trajectory written by :meth:`save` (same ``format`` rule)."""
        path = Path(path)
        fmt = one_of("format", format or path.suffix.lstrip(".").lower(), FORMATS)
        if fmt == "npz":
            with np.load(path) as data:
                columns = {k: data[k] for k in data.files}
        elif fmt == "mat":
            from scipy.io import loadmat

            raw = loadmat(path, squeeze_me=False)
            columns = {k: v for k, v in raw.items() if not k.startswith("__")}
            columns["outcome"] = np.char.strip(np.atleast_1d(columns["outcome"]).astype(str))
            columns = {k: (v if k in CHANNELS else np.ravel(v)) for k, v in columns.items()}
        else:
            columns = _read_csv(path)
        return cls(
            np.ravel(columns["time"]),
            {k: np.atleast_2d(columns[k]) for k in CHANNELS if k in columns},
            np.ravel(columns["outcome"]),
            np.ravel(columns["end_time"]),
            Metrics(*(np.ravel(columns[f"metric_{name}"]).astype(float) for name in METRIC_NAMES)),
            float(np.ravel(columns["sample_time"])[0]),
            float(np.ravel(columns["control_start"])[0]),
        )


def _fmt(x: Any) -> str:
    return repr(float(x)) if isinstance(x, (float, np.floating)) else str(x)


def _read_csv(path: Path) -> dict[str, np.ndarray]:
    columns: dict[str, Any] = {}
    with open(path, encoding="utf-8") as fh:
        lines = fh.read().splitlines()
    body = next((k for k, line in enumerate(lines) if not line.startswith("# ")), len(lines))
    for line in lines[:body]:
        key, _, values = line[2:].partition(": ")
        items = values.split(",")
        columns[key] = np.array(items) if key == "outcome" else np.array(items, dtype=float)
    header = lines[body].split(",") if body < len(lines) else [""]
    if header[0] != "time":
        raise MaglevError(f"{path} is not a maglevkit trajectory CSV (no 'time' header)")
    data = np.array([row.split(",") for row in lines[body + 1 :]], dtype=float).reshape(
        -1, len(header)
    )
    columns["time"] = data[:, 0]
    n = columns["outcome"].size
    for c, name in enumerate(dict.fromkeys(h.split("[")[0] for h in header[1:])):
        columns[name] = data[:, 1 + c * n : 1 + (c + 1) * n].T
    return columns
