"""impact, sweep and bounce against the command line's --json: the same numbers."""

import numpy as np
import pandas as pd
import pytest

import leidenfrost as lf
from conftest import without_wall


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        ({"height": 0.035}, ["--height", "0.035"]),
        ({"height": 0.02, "hot": False}, ["--height", "0.02", "--cold"]),
        (
            {"height": 0.05, "kappa": 0.5, "n": 51, "stepper": "explicit", "dt": 5e-8},
            ["--height", "0.05", "--kappa", "0.5", "--n", "51", "--stepper", "explicit", "--dt", "5e-8"],
        ),
    ],
)
def test_impact_equals_the_command_line(cli, kwargs, flags):
    got = lf.impact(progress=False, **kwargs)
    assert without_wall(got) == without_wall(cli("impact", "--json", *flags))
    assert got["rebound_height"] > 0 and np.isfinite(got["energy_change"])


def test_impact_trace_is_the_command_lines_csv(cli, tmp_path):
    got = lf.impact(height=0.035, trace=True, trace_interval=1e-5, progress=False)
    trace = got.pop("trace")
    path = tmp_path / "trace.csv"
    want = cli("impact", "--json", "--height", "0.035", "--trace", path, "--trace-interval", "1e-5")
    assert without_wall(got) == without_wall(want)
    csv = pd.read_csv(path)
    assert list(trace.columns) == list(csv.columns)
    assert all(trace[c].dtype == np.float64 for c in trace.columns)
    pd.testing.assert_frame_equal(trace, csv, check_exact=True)
    # Time since first touch [s], sampled at the first step past each interval.
    assert trace["t"].iloc[0] >= 0 and (np.diff(trace["t"]) >= 1e-5 * (1 - 1e-9)).all()


def test_sweep_is_fig_4d_as_the_command_line_gives_it(cli):
    df = lf.sweep(from_height=0.005, to_height=0.08, points=5, n=41, progress=False)
    want = cli("sweep", "--json", "--from", "0.005", "--to", "0.08", "--points", "5", "--n", "41")
    assert df.to_dict("records") == want["points"]
    assert list(df.columns) == list(want["points"][0].keys())
    assert df.attrs["equilibrium_height"] == want["equilibrium_height"]
    assert df.attrs["crossings"] == want["crossings"] and df.attrs["n"] == 41
    assert (df["drop_height"].diff().dropna() > 0).all()
    # Fig. 4d: a cold plate only takes energy; a hot one gives some back.
    assert (df["rebound_cold"] < df["drop_height"]).all()
    assert (df["rebound_hot"] > df["rebound_cold"]).all()


def test_bounce_per_bounce_equals_the_command_line(cli):
    df = lf.bounce(height=0.04, bounces=6, fluctuations=True, seed=3, n=41, progress=False)
    want = cli("bounce", "--json", "--height", "0.04", "--bounces", "6", "--fluctuations", "--seed", "3", "--n", "41")
    assert df.to_dict("records") == want["bounces"]
    assert len(df) == 6 and list(df["index"]) == list(range(6))
    summary = {k: v for k, v in want.items() if k != "bounces"}
    assert without_wall(df.attrs) == without_wall(summary)
    full = lf.bounce(experiment="fig1d", n=41, progress=False, full=True)
    assert without_wall(full) == without_wall(cli("bounce", "--json", "--experiment", "fig1d", "--n", "41"))
    assert full["came_to_rest"]


def test_bad_model_keywords_raise_the_command_lines_message(cli):
    with pytest.raises(lf.SceneError) as e:
        lf.impact(kappa=-1.0, progress=False)
    p = cli("impact", "--kappa", "-1", check=False)
    assert p.returncode == 2
    assert str(e.value) == p.stderr.strip().removeprefix("error: ").replace("--kappa", "kappa")
    assert isinstance(e.value, ValueError)
    with pytest.raises(lf.SceneError, match="kapa"):
        lf.impact(kapa=1.0, progress=False)
    with pytest.raises(lf.SceneError, match="youngs_modulus"):
        lf.impact(youngs_modulus=1e5, progress=False)
    with pytest.raises(lf.SceneError, match="height"):
        lf.impact(height=-1.0, progress=False)
    with pytest.raises(lf.SceneError, match="to_height"):
        lf.sweep(from_height=0.05, to_height=0.01, progress=False)
    with pytest.raises(lf.SceneError, match="accuracy"):
        lf.impact(dt=1e-7, accuracy=1e-3, progress=False)
