"""Trajectory files round-trip in every format; indexing gives runs."""

import numpy as np
import pytest

from maglevkit.errors import MaglevError
from maglevkit.sim import Scenario, Trajectory, simulate


@pytest.fixture(scope="module")
def batch(ideal_rig, make_pd):
    pd = make_pd(ideal_rig)
    return simulate(ideal_rig, pd, Scenario(duration=0.8, setpoint=[1e-3, 1.5e-3, 4.9e-3]))


@pytest.mark.parametrize("fmt", ["csv", "npz", "mat"])
@pytest.mark.parametrize("runs", [slice(None), 1])
def test_round_trip(batch, tmp_path, fmt, runs):
    traj = batch[runs]
    path = traj.save(tmp_path / f"run.{fmt}")
    back = Trajectory.load(path)
    assert np.array_equal(back.time, traj.time)
    assert tuple(back.channels) == tuple(traj.channels)
    for name, arr in traj.channels.items():
        assert np.array_equal(back.channels[name], arr), name
    assert back.outcome.tolist() == traj.outcome.tolist()
    assert np.array_equal(back.end_time, traj.end_time)
    for name, values in traj.metrics.as_dict().items():
        assert np.array_equal(getattr(back.metrics, name), values), name
    assert (back.sample_time, back.control_start) == (traj.sample_time, traj.control_start)


def test_indexing_and_outcomes(batch):
    assert len(batch) == 3 and batch.z.shape == (3, 801)
    one = batch[2]
    assert len(one) == 1 and one.z.shape == (1, 801)
    assert np.array_equal(one.z[0], batch.z[2])
    assert set(batch.outcome) <= {"levitating", "fell", "hit_solenoid", "diverged", "saturated"}
    assert "Trajectory(n=3" in repr(batch)


def test_save_is_atomic_and_checks_the_format(batch, tmp_path):
    with pytest.raises(MaglevError, match="^format must be one of 'csv', 'npz', 'mat'"):
        batch.save(tmp_path / "run.txt")
    assert not list(tmp_path.iterdir())
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(MaglevError, match="not a maglevkit trajectory CSV"):
        Trajectory.load(tmp_path / "bad.csv")
