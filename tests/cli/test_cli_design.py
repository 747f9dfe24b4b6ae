"""``maglev design`` prints gains, poles and margins; bad input is one line, exit 2."""

from maglevkit.cli import main


def test_design_prints_every_controller(capsys):
    assert main(["design"]) == 0
    out = capsys.readouterr().out
    for text in (
        "[pd] stable",
        "[mpd] stable",
        "[tdc] stable",
        "[tdc-fd] stable",
        "kp = ",
        "A/m",
        "observer_gain",
        "margins:",
        "+/-39.7",
        "(unstable)",
    ):
        assert text in out


def test_design_rejects_a_bad_operating_point(capsys):
    assert main(["design", "--z0", "-1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--z0 must be" in err
