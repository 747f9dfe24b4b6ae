"""Declared layouts of packed vectors: indices, packing by name, blocks, Numba constants."""

import numpy as np
import pytest
from numba import njit

from maglevkit.layout import Layout, concat
from maglevkit.plant import Rig, vectors

HEAD = Layout("head", [("kind", "", "code"), ("mass", "kg", "mass")])
BLOCK = HEAD.then("block", [("k", "N/m", "stiffness")])
IDX = BLOCK.index


@njit(cache=True)
def _read(p):
    return p[IDX.k] * 2.0


def test_indices_are_absolute_and_compile_to_constants():
    assert HEAD.index == (0, 1) and HEAD.index.mass == 1 and BLOCK.index.k == 2
    assert (BLOCK.start, BLOCK.stop, len(BLOCK)) == (2, 3, 1)
    assert _read(np.array([0.0, 0.0, 4.0])) == 8.0
    assert [s.name for s in BLOCK] == ["k"] and BLOCK["k"].unit == "N/m" and "k" in BLOCK


def test_packing_takes_every_slot_by_name():
    assert HEAD.pack({"mass": 2.0, "kind": 1}).tolist() == [1.0, 2.0]
    with pytest.raises(ValueError, match=r"missing \['mass'\], unknown \['mas'\]"):
        HEAD.pack({"kind": 1, "mas": 2.0})
    rows = HEAD.pack_rows({"kind": 1.0, "mass": [1.0, 2.0, 3.0]})
    assert rows.shape == (3, 2) and rows.flags.c_contiguous and rows[:, 0].tolist() == [1.0] * 3
    assert HEAD.pack_rows({"kind": 1.0, "mass": 2.0}).shape == (1, 2)
    with pytest.raises(ValueError, match="share one length"):
        HEAD.pack_rows({"kind": [1.0, 2.0], "mass": [1.0, 2.0, 3.0]})
    assert HEAD.unpack([1.0, 2.0]) == {"kind": 1.0, "mass": 2.0}


def test_blocks_join_only_where_they_belong():
    v = concat((HEAD, {"kind": 0, "mass": 1.0}), (BLOCK, {"k": 3.0}))
    assert v.tolist() == [0.0, 1.0, 3.0]
    with pytest.raises(ValueError, match="starts at 2"):
        concat((BLOCK, {"k": 3.0}))


@pytest.mark.parametrize(
    ("slots", "words"),
    [
        ([("a b", "", "")], "identifier"),
        ([("_a", "", "")], "identifier"),
        ([("a", "furlong", "")], "units.SCALE"),
        ([("a", "", ""), ("a", "", "")], "unique"),
    ],
)
def test_a_bad_declaration_fails_at_import(slots, words):
    with pytest.raises(ValueError, match=words):
        Layout("bad", slots)


@pytest.mark.parametrize("kind", ["hall", "ideal"])
def test_the_rig_packs_the_declared_sensor_vector(kind):
    rig = Rig.paper().with_(**{"sensor.kind": kind})
    sp = rig.sensor_params()
    block = vectors.HALL_SENSOR if kind == "hall" else vectors.IDEAL_SENSOR
    assert sp.size == block.stop
    assert sp[vectors.SP.kind] == ("ideal", "hall").index(kind)
    assert sp[vectors.SP.adc_levels] == 2.0**rig.adc.bits
    if kind == "hall":
        assert sp[vectors.HALL.sensitivity] == rig.sensor.sensitivity
        assert sp[vectors.HALL.bscale] == rig.magnet.bscale
    else:
        assert sp[vectors.IDEAL.gain] == rig.sensor.ideal_gain


@pytest.mark.parametrize("law", ["experimental", "theoretical", "linear"])
def test_the_rig_packs_the_declared_plant_vector(law):
    rig = Rig.paper().with_(**{"force.law": law})
    pp = rig.plant_params()
    assert vectors.PLANT.unpack(pp)["mass"] == rig.mass
    assert pp[vectors.PP.law] == ("experimental", "theoretical", "linear").index(law)
    if law == "experimental":
        assert pp.size == vectors.EXPERIMENTAL_LAW.stop and pp[vectors.EXP.c2] == rig.force.c2
    elif law == "linear":
        assert pp.size == vectors.LINEAR_LAW.stop
        assert pp[vectors.LIN.F0] == pytest.approx(rig.mass * rig.gravity)
    else:
        n = int(pp[vectors.TAB.n])
        assert n == rig.force.table_points and pp.size == vectors.TABLE_LAW.stop + 3 * n
        assert pp[vectors.TAB.uniform] == 1.0
