"""run: the summary, tracks, impacts and deaths of the command line's run, as DataFrames;
the recording; the track statistics and trackpy's emsd on the returned tracks."""

import numpy as np
import pandas as pd
import pytest

import leidenfrost as lf
from conftest import SCENES, without_wall

FIG1A = SCENES / "fig1a.toml"


@pytest.fixture(scope="module")
def fig1a():
    return lf.run(FIG1A, duration=3.0, progress=False)


def test_run_equals_the_command_lines_run(cli, tmp_path, fig1a):
    paths = {k: tmp_path / f"{k}.csv" for k in ("tracks", "impacts", "deaths")}
    want = cli(
        "run", FIG1A, "--duration", "3", "--json", "--no-scene-outputs",
        "--tracks", paths["tracks"], "--impacts", paths["impacts"], "--deaths", paths["deaths"],
    )
    assert without_wall(fig1a.summary) == without_wall(want)
    tracks = pd.read_csv(paths["tracks"])
    t = fig1a.tracks
    assert list(t.columns) == ["frame", "particle", "x", "y", "t", "z", "vx", "vy", "vz"]
    assert t["frame"].dtype == np.int64 and t["particle"].dtype == np.int64
    assert all(t[c].dtype == np.float64 for c in ["x", "y", "t", "z", "vx", "vy", "vz"])
    for c in ["t", "x", "y", "z", "vx", "vy", "vz"]:
        np.testing.assert_array_equal(t[c].to_numpy(), tracks[c].to_numpy())
    np.testing.assert_array_equal(t["particle"].to_numpy(), tracks["id"].to_numpy())
    # SI units: at frame 0 each centre is its listed start, z = the bottom's height + a radius
    # (to rapier's single precision).
    start = t[t["frame"] == 0]
    scene = lf.Scene.load(FIG1A).to_dict()
    r = scene["sphere"]["diameter"] / 2
    np.testing.assert_allclose(start["z"], [s["position"][2] + r for s in scene["spheres"]], rtol=0, atol=1e-7)
    np.testing.assert_allclose(start["x"], [s["position"][0] for s in scene["spheres"]], rtol=0, atol=1e-7)
    # frame = t / interval, whole.
    np.testing.assert_allclose(t["frame"] * fig1a.frame_interval, t["t"], rtol=0, atol=1e-12)
    impacts = pd.read_csv(paths["impacts"])
    assert list(fig1a.impacts.columns) == ["t", "particle", *impacts.columns[2:]]
    np.testing.assert_array_equal(fig1a.impacts["particle"], impacts["id"])
    for c in impacts.columns[2:]:
        np.testing.assert_array_equal(fig1a.impacts[c].to_numpy(), impacts[c].to_numpy())
    assert len(fig1a.impacts) == want["impacts"] > 0
    assert list(fig1a.deaths.columns) == ["t", "particle", "cause", "impacts", "mass"]
    assert len(fig1a.deaths) == len(pd.read_csv(paths["deaths"])) == 0


def test_deaths_of_an_ageing_run(cli, tmp_path):
    scene = lf.Scene.load(SCENES / "lifetime.toml").set("duration", 4.0)
    scene.set("ageing.fracture_mean_impacts", 5.0)
    toml = tmp_path / "s.toml"
    toml.write_text(scene.to_toml())
    r = lf.run(scene, fidelity="restitution", progress=False)
    deaths = tmp_path / "d.csv"
    want = cli("run", toml, "--json", "--no-scene-outputs", "--fidelity", "restitution", "--deaths", deaths)
    assert without_wall(r.summary) == without_wall(want)
    d = pd.read_csv(deaths)
    assert len(r.deaths) == len(d) > 0
    assert list(r.deaths["cause"]) == list(d["cause"])
    np.testing.assert_array_equal(r.deaths["t"], d["t"])
    np.testing.assert_array_equal(r.deaths["impacts"], d["impacts"])
    assert set(r.deaths["cause"]) <= {"fracture", "boiled_away", "lost"}


def test_the_recording_is_written_whole(tmp_path):
    rrd = tmp_path / "run.rrd"
    r = lf.run(FIG1A, duration=0.5, rrd=rrd, progress=False)
    assert r.rrd == str(rrd) and rrd.stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["run.rrd"]
    with pytest.raises(lf.SceneError, match="rrd"):
        lf.run(FIG1A, duration=0.5, rrd=tmp_path / "no" / "such" / "dir.rrd", progress=False)


def test_run_refuses_bad_options_with_the_command_lines_names():
    with pytest.raises(lf.SceneError, match="duration"):
        lf.run(FIG1A, duration=-1.0, progress=False)
    with pytest.raises(lf.SceneError, match="fidelity"):
        lf.run(FIG1A, duration=0.1, fidelity="exact", progress=False)
    with pytest.raises(lf.SceneError, match="threads"):
        lf.run(FIG1A, duration=0.1, threads=100000, progress=False)


def test_track_stats_equal_the_command_lines_tracks(cli, tmp_path, fig1a):
    csv = tmp_path / "tracks.csv"
    cli("run", FIG1A, "--duration", "3", "--json", "--no-scene-outputs", "--tracks", csv)
    scene = lf.Scene.load(FIG1A)
    want = cli("tracks", csv, "--scene", FIG1A, "--json", "--max-lag", "60")
    got = lf.track_stats(fig1a.tracks, scene=scene, max_lag=60, progress=False)
    assert got == want["datasets"][0]["stats"]
    assert got["msd"]["max_lag"] == 60 and got["particles"] == 5


def test_two_datasets_are_compared_as_the_command_line_compares_them(cli, tmp_path, fig1a):
    other = lf.run(lf.Scene.load(FIG1A).set("kicks.fraction", 0.5), duration=3.0, progress=False)
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    cli("run", FIG1A, "--duration", "3", "--json", "--no-scene-outputs", "--tracks", a)
    scene_b = tmp_path / "b.toml"
    scene_b.write_text(lf.Scene.load(FIG1A).set("kicks.fraction", 0.5).to_toml())
    cli("run", scene_b, "--duration", "3", "--json", "--no-scene-outputs", "--tracks", b)
    want = cli("tracks", a, b, "--json")
    got = lf.track_stats(fig1a.tracks, other.tracks, names=[str(a), str(b)], progress=False)
    assert got["comparisons"] == want["comparisons"]
    assert got["datasets"] == want["datasets"]
    assert got["comparisons"][0]["distance"]["speed_ks"] > 0


def test_trackpy_pixels_equal_the_command_lines_reading(cli, tmp_path, fig1a):
    mpp, fps, centre = 3e-4, 120.0, 511.5
    t = fig1a.tracks
    px = pd.DataFrame({
        "frame": t["frame"], "particle": t["particle"],
        "x": centre + t["x"] / mpp, "y": centre - t["y"] / mpp,
    })
    path = tmp_path / "px.csv"
    px.to_csv(path, index=False)
    want = cli("tracks", path, "--json", "--metres-per-pixel", mpp, "--fps", fps, "--origin-px", f"{centre},{centre}")
    got = lf.track_stats(px, metres_per_pixel=mpp, fps=fps, origin_px=(centre, centre), progress=False)
    assert got == want["datasets"][0]["stats"]
    with pytest.raises(lf.SceneError, match="metres_per_pixel|fps"):
        lf.track_stats(px, progress=False)
    with pytest.raises(lf.SceneError, match="columns"):
        lf.track_stats(px.rename(columns={"x": "col"}), progress=False)


def test_trackpy_emsd_equals_the_tools_msd(fig1a):
    tp = pytest.importorskip("trackpy")
    tp.quiet()
    fps = 1.0 / fig1a.frame_interval
    tools = lf.msd(fig1a.tracks, max_lag=120, progress=False)
    em = tp.emsd(fig1a.tracks, mpp=1.0, fps=fps, max_lagtime=120, pos_columns=["x", "y"])
    # trackpy's lag times are frame / fps, as the tool's.
    at = em.reindex(tools.index, method="nearest", tolerance=1e-9)
    assert at.notna().all() and len(tools) > 20
    np.testing.assert_allclose(at.to_numpy(), tools["msd"].to_numpy(), rtol=1e-9, atol=0)
    # Ballistic at the shortest lags, before the kicks and collisions randomise the walk.
    assert tools["msd"].is_monotonic_increasing


def test_progress_is_reported_as_the_run_goes():
    seen = []
    scene = lf.Scene.load(FIG1A)
    lf._native.run(scene._native, 4.0, None, None, None, None, None, lambda *a: seen.append(a))
    assert len(seen) >= 2
    what, _, of, piece = seen[0]
    assert what == "run: world steps" and of == 4000
    done = [d for w, d, o, p in seen if p == piece]
    assert done == sorted(done) and done[-1] <= of
    # progress=True draws tqdm's bar on stderr and returns the same numbers.
    a = lf.run(scene, duration=0.5, progress=True)
    b = lf.run(scene, duration=0.5, progress=False)
    pd.testing.assert_frame_equal(a.tracks, b.tracks, check_exact=True)


def test_a_polars_dataframe_gives_the_same_statistics(fig1a):
    pl = pytest.importorskip("polars")
    frame = pl.from_pandas(fig1a.tracks)
    assert lf.track_stats(frame, max_lag=30, progress=False) == lf.track_stats(
        fig1a.tracks, max_lag=30, progress=False
    )


def test_a_camera_films_the_tracks_as_the_command_lines_trackpy_format(cli, tmp_path):
    camera = {"fps": 60.0, "width": 256, "height": 256}
    r = lf.run(FIG1A, duration=2.0, camera=camera, progress=False)
    path = tmp_path / "tp.csv"
    want = cli("run", FIG1A, "--duration", "2", "--json", "--no-scene-outputs", "--tracks", path,
               "--tracks-format", "trackpy", "--fps", "60", "--width", "256", "--height", "256")
    assert without_wall(r.summary) == without_wall(want)
    csv = pd.read_csv(path)
    assert list(r.tracks.columns) == ["frame", "particle", "x", "y", "t"]
    for c in ["frame", "particle", "x", "y"]:
        np.testing.assert_array_equal(r.tracks[c].to_numpy(), csv[c].to_numpy())
    assert r.tracks["frame"].max() == 120 and r.frame_interval == 1 / 60
    np.testing.assert_array_equal(r.tracks["t"], r.tracks["frame"] / 60.0)
    # Pixels: the plate's centre at the image centre, inside the image.
    assert r.tracks["x"].between(-0.5, 255.5).all() and r.tracks["y"].between(-0.5, 255.5).all()
    with pytest.raises(lf.SceneError, match="width"):
        lf.run(FIG1A, duration=0.1, camera={"width": 255}, progress=False)
