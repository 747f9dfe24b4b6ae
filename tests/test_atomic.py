"""Result files are written whole or not at all."""

import os
import stat

import pytest

from maglevkit.atomic import atomic_path, write_text


def test_failed_write_leaves_the_old_file(tmp_path):
    target = tmp_path / "report.md"
    write_text(target, "old")
    with pytest.raises(RuntimeError), atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("crash mid-write")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]


def test_successful_write_replaces_with_the_usual_permissions(tmp_path):
    target = tmp_path / "sub" / "claims.json"
    write_text(target, "{}")
    assert target.read_text() == "{}"
    mask = os.umask(0o022)
    os.umask(mask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~mask
