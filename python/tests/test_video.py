"""render and calibrate_kicks against the command line's render and calibrate-kicks."""

import pandas as pd
import pytest

import leidenfrost as lf
from conftest import SCENES, without_wall

FIG1A = SCENES / "fig1a.toml"
CAMERA = ["--fps", "60", "--width", "128", "--height", "128"]


def test_render_writes_the_command_lines_video_and_truth(cli, tmp_path):
    ours, theirs = tmp_path / "ours", tmp_path / "theirs"
    ours.mkdir()
    theirs.mkdir()
    got = lf.render(FIG1A, ours / "v.mp4", truth=ours / "truth.csv", fps=60, width=128, height=128,
                    duration=1.0, jitter_px=0.5, seed=2, progress=False)
    want = cli("render", FIG1A, "--out", theirs / "v.mp4", "--truth", theirs / "truth.csv", *CAMERA,
               "--duration", "1", "--jitter-px", "0.5", "--seed", "2", "--json")
    for k in ("out", "truth"):
        got.pop(k), want.pop(k)
    assert without_wall(got) == without_wall({**want, "video": None})
    assert got["frames"] == 61 and got["format"] == "mp4"
    assert (ours / "truth.csv").read_bytes() == (theirs / "truth.csv").read_bytes()
    assert (ours / "v.mp4").read_bytes() == (theirs / "v.mp4").read_bytes()
    truth = pd.read_csv(ours / "truth.csv")
    assert list(truth.columns)[:4] == ["frame", "particle", "x", "y"]
    assert truth["frame"].max() == 60 and truth["particle"].nunique() == 5


def test_render_refuses_bad_options_and_leaves_nothing(tmp_path):
    with pytest.raises(lf.SceneError, match="blur"):
        lf.render(FIG1A, tmp_path / "v.mp4", blur=2.0, progress=False)
    with pytest.raises(lf.SceneError, match="width"):
        lf.render(FIG1A, tmp_path / "v.mp4", width=127, progress=False)
    assert list(tmp_path.iterdir()) == []


def test_calibrate_kicks_fits_as_the_command_line_fits(cli, tmp_path):
    truth = tmp_path / "truth.csv"
    cli("render", FIG1A, "--out", tmp_path / "v.mp4", "--truth", truth, *CAMERA, "--duration", "6", "--json")
    video = pd.read_csv(truth)
    search = dict(duration=4.0, grid=2, iterations=2, repeats=1)
    mpp = lf.render(FIG1A, tmp_path / "w.mp4", fps=60, width=128, height=128, duration=0.1,
                    progress=False)["metres_per_pixel"]
    got = lf.calibrate_kicks(video, FIG1A, fps=60, metres_per_pixel=mpp, width=128, height=128,
                             fidelity="restitution", progress=False, **search)
    want = cli("calibrate-kicks", "--video-tracks", truth, "--scene", FIG1A, "--fps", "60",
               "--metres-per-pixel", mpp, "--width", "128", "--height", "128",
               "--fidelity", "restitution", "--duration", "4", "--grid", "2", "--iterations", "2",
               "--repeats", "1", "--json")
    assert without_wall(got["fit"]) == without_wall(want["fit"])
    fit = got["fit"]
    assert 0.02 <= fit["fraction"] <= 1.0 and 0.0 <= fit["retention"] <= 0.97
