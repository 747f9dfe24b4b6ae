"""Designs kept on disk (control.cache): the same gains bit for bit, and a new key for a
new rig, new specifications or new code."""

import dataclasses
import shutil

import numpy as np
import pytest

from maglevkit.control import cache, designed
from maglevkit.control import design as D
from maglevkit.plant import Rig


@pytest.fixture
def folder(tmp_path):
    cache.enable(tmp_path)
    yield tmp_path
    cache.disable()


def same_design(d1, d2):
    """Every gain, pole and operating value equal bit for bit."""
    assert (d1.z0, d1.i0, d1.a, d1.b) == (d2.z0, d2.i0, d2.a, d2.b)
    assert d1.loops.keys() == d2.loops.keys()
    for name in d1.loops:
        p1, p2 = d1.loops[name].controller.params, d2.loops[name].controller.params
        assert p1.tobytes() == p2.tobytes(), name
        assert d1.loops[name].poles_z.tobytes() == d2.loops[name].poles_z.tobytes(), name


def test_a_stored_design_is_the_computed_one_bit_for_bit(folder, monkeypatch):
    rig = Rig.paper()
    cache.disable()
    fresh = D.rig_design(rig)
    cache.enable(folder)
    first = D.rig_design(rig)  # computed and stored
    assert len(list(folder.glob("design-*.pickle"))) == 1

    def no_compute(*args):
        raise AssertionError("the stored design was not read")

    monkeypatch.setattr(D, "_rig_design", no_compute)
    again = D.rig_design(rig)
    same_design(fresh, first)
    same_design(fresh, again)
    # margins are computed on first use, stored, and the same from the store
    assert again.loops["pd"].margins == fresh.loops["pd"].margins
    assert len(list(folder.glob("margins-*.pickle"))) == 1
    monkeypatch.setattr(D, "margins", no_compute)
    assert D.rig_design(rig).loops["pd"].margins == fresh.loops["pd"].margins


def test_another_rig_or_specs_is_designed_afresh(folder):
    rig = Rig.paper()
    base = D.rig_design(rig)
    heavier = D.rig_design(dataclasses.replace(rig, mass=rig.mass * 1.1))
    slower = D.rig_design(rig, specs=D.Specs(pd_settling_time=0.2))
    at_2mm = D.rig_design(rig, z0=2e-3)
    assert len(list(folder.glob("design-*.pickle"))) == 4
    for other in (heavier, slower, at_2mm):
        assert other.loops["pd"].controller.params.tobytes() != (
            base.loops["pd"].controller.params.tobytes()
        )
    cache.disable()
    same_design(heavier, D.rig_design(dataclasses.replace(rig, mass=rig.mass * 1.1)))


@pytest.mark.parametrize("module", ["control/pd.py", "plant/kernels.py", "validate.py"])
def test_an_edit_of_the_code_changes_the_digest(tmp_path, module):
    root = tmp_path / "maglevkit"
    for folder in cache.SOURCES:
        (root / folder).mkdir(parents=True, exist_ok=True)
        for path in (cache.PACKAGE / folder).glob("*.py"):
            shutil.copy(path, root / folder / path.name)
    before = cache.code_digest(root)
    assert before == cache.code_digest.__wrapped__(cache.PACKAGE)  # a copy: the same code
    with (root / module).open("a") as f:
        f.write("\n# an edit\n")
    assert cache.code_digest.__wrapped__(root) != before


def test_new_code_does_not_read_an_old_entry(folder, monkeypatch):
    rig = Rig.paper()
    D.rig_design(rig)
    monkeypatch.setattr(cache, "code_digest", lambda root=cache.PACKAGE: "other code")
    calls = []
    real = D._rig_design
    monkeypatch.setattr(D, "_rig_design", lambda *a: calls.append(1) or real(*a))
    D.rig_design(rig)
    assert calls == [1]
    assert len(list(folder.glob("design-*.pickle"))) == 2


def test_a_damaged_entry_is_computed_again_and_replaced(folder):
    rig = Rig.paper()
    good = D.rig_design(rig)
    (entry,) = folder.glob("design-*.pickle")
    entry.write_bytes(b"not a pickle")
    again = D.rig_design(rig)
    same_design(good, again)
    assert entry.read_bytes() != b"not a pickle"


def test_off_by_default_and_bounded(tmp_path, monkeypatch):
    calls = []
    assert cache.memo("x", 1, lambda: calls.append(1) or 7) == 7
    cache.memo("x", 1, lambda: calls.append(1) or 7)
    assert calls == [1, 1]  # nothing kept without enable()
    monkeypatch.setattr(cache, "MAX_ENTRIES", 2)
    cache.enable(tmp_path)
    try:
        for k in range(3):
            assert cache.memo("x", k, lambda k=k: np.arange(k)).tolist() == list(range(k))
    finally:
        cache.disable()
    assert len(list(tmp_path.glob("x-*.pickle"))) == 2


def test_the_kept_controllers_are_the_designed_ones_bit_for_bit(folder):
    rig = Rig.paper()
    cache.disable()
    fresh = D.rig_design(rig).controllers()
    assert designed.stored(rig, None, D.Specs()) is None  # the cache is off
    cache.enable(folder)
    assert designed.stored(rig, None, D.Specs()) is None  # nothing kept yet
    kept = D.default_controllers(rig)
    again = designed.stored(rig, None, D.Specs())
    assert kept.keys() == again.keys() == fresh.keys()
    for name, c in fresh.items():
        for other in (kept[name], again[name]):
            assert type(other) is type(c) and other.sample_time == c.sample_time
            assert other.params.tobytes() == c.params.tobytes(), name
    # another z0 or other specs are other entries
    assert designed.stored(rig, 2e-3, D.Specs()) is None
    assert designed.stored(rig, None, D.Specs(pd_settling_time=0.2)) is None
