"""PNGs drawn by worker processes are the PNGs drawn in place, written when the block ends;
a stopped block leaves no worker behind."""

import numpy as np
import pytest

from maglevkit.report import figures as F


def _panels(k):
    t = np.linspace(0.0, 1.0, 200)
    return [F.Panel(f"run {k}", "time (s)", "position (mm)",
                    (F.Series("z", t, np.sin((k + 1) * t)), F.Series("r", t, t, "--")))]


def test_parallel_pngs_equal_the_ones_drawn_in_place(tmp_path):
    for k in range(3):
        F.write_figure(tmp_path / f"serial{k}.png", _panels(k), title="t")
    with F.rendering_in_parallel(workers=2):
        for k in range(3):
            F.write_figure(tmp_path / f"parallel{k}.png", _panels(k), title="t")
    for k in range(3):
        serial = (tmp_path / f"serial{k}.png").read_bytes()
        assert serial == (tmp_path / f"parallel{k}.png").read_bytes()
        assert (tmp_path / f"parallel{k}.csv").read_text() == (
            tmp_path / f"serial{k}.csv").read_text()


def test_a_drawing_error_in_a_worker_is_raised_at_the_end(tmp_path):
    bad = [F.Panel("p", "x", "y", (F.Series("a", [0.0, 1.0], [0.0, 1.0], style="not a style"),))]
    with pytest.raises(ValueError), F.rendering_in_parallel(workers=1):
        F.write_figure(tmp_path / "bad.png", bad)
    assert not (tmp_path / "bad.png").exists()


def test_section2_pngs_drawn_by_workers_equal_the_ones_drawn_in_place(tmp_path):
    from maglevkit.experiments.paper import section2_data
    from maglevkit.plant import Rig
    from maglevkit.report.section2_plots import write_section2

    data = section2_data(Rig.paper(), map_grid=(5, 7))
    serial = write_section2(data, tmp_path / "serial")
    with F.rendering_in_parallel(workers=2):
        parallel = write_section2(data, tmp_path / "parallel")
    for (_, png_s, _), (_, png_p, _) in zip(serial, parallel, strict=True):
        assert png_s.read_bytes() == png_p.read_bytes()


def test_an_exception_in_the_block_terminates_the_workers(tmp_path):
    import multiprocessing

    with pytest.raises(KeyboardInterrupt), F.rendering_in_parallel(workers=2):
        workers = multiprocessing.active_children()
        assert len(workers) == 2
        F.write_figure(tmp_path / "a.png", _panels(0))
        raise KeyboardInterrupt  # as Ctrl-C while figures are handed over
    for w in workers:
        w.join(5)
        assert not w.is_alive()
    assert not multiprocessing.active_children()
