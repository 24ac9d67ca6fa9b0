"""The mode animation: what the page contains (decoded meshcat commands), the live server, the CLI and its errors.

The browser itself is tested in ``test_browser.py``.
"""

import os
import re
import time
import urllib.request
from pathlib import Path

import meshcat.transformations as mtf
import numpy as np
import pytest

from srrr_pin import FootCompliance, SrrrPinError, build_model, named_pose, set_pose
from srrr_pin import visualization as viz
from srrr_pin.cli import main
from srrr_pin.core.interpolation import platform_displacements, rod_displacements

PEAK = viz.KEYFRAMES_PER_PERIOD // 4  # keyframe of sin = 1


def _posed(pose="paper1", t=1, effects=()):
    model = build_model(elements_per_rod=t, effects=effects)
    data = model.createData()
    set_pose(model, data, named_pose(pose))
    return model, data


@pytest.fixture(scope="module")
def page():
    """paper1, modes 1 and 3, one element per rod: any bend along a rod comes from the shape functions."""
    model, data = _posed()
    html = viz.animation_html(model, data, [1, 3])
    return model, data, html, viz.page_commands(html)


def _tracks(commands):
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    out = {a["path"]: {t["name"]: np.array([k["value"] for k in t["keys"]]) for t in a["clip"]["tracks"]}
           for a in anim["animations"]}
    return anim, out


def _placement(track, frame):
    """4x4 world matrix (rotation and scale) of an animated node at a keyframe."""
    x, y, z, w = track[".quaternion"][frame]
    T = mtf.quaternion_matrix([w, x, y, z])
    T[:3, :3] = T[:3, :3] * track[".scale"][frame][None, :] if ".scale" in track else T[:3, :3]
    T[:3, 3] = track[".position"][frame]
    return T


def _static_transform(commands, path):
    (cmd,) = [c for c in commands if c["type"] == "set_transform" and c["path"] == path]
    return np.array(cmd["matrix"]).reshape(4, 4).T


def test_page_is_self_contained(page):
    _, _, html, _ = page
    urls = set(re.findall(r"\b(?:https?|wss?|ftp)://[^\s\"'<>)]+", html))
    # an XML namespace name (dat.gui), never fetched, and the live viewer's connect(), never called here
    assert urls == {"http://www.w3.org/1999/xhtml", "ws://${location.host}`"}
    assert "viewer.connect(" not in html
    assert not re.search(r"[\"'(]//[a-z0-9-]+\.[a-z]", html)  # no protocol-relative URL either
    assert not re.search(r"<(script|link|img|iframe)[^>]+(src|href)\s*=", html, re.IGNORECASE)
    assert "viewer.handle_command_bytearray" in html and "<title>srrr-pin: paper1, modes 1, 3</title>" in html


def test_page_draws_the_urdf_robot_through_pinocchio(page):
    _, data, _, commands = page
    paths = {c["path"] for c in commands if c["type"] == "set_object"}
    ghost = {p for p in paths if p.startswith("/meshcat/undeformed/visuals/")}
    assert len(ghost) == 13  # platform + 12 rods of the URDF
    g = data.geometry
    T = _static_transform(commands, "/meshcat/undeformed/visuals/platform_0")
    assert np.allclose(T[:3, 3], g.origin, atol=1e-12)
    T = _static_transform(commands, "/meshcat/undeformed/visuals/limb3_bc_0")
    assert np.allclose(T[:3, 3], 0.5 * (g.points[2, 1] + g.points[2, 2]), atol=1e-12)  # B3C3 cylinder centre


def _segments(tracks, root):
    return sorted((p for p in tracks if p.startswith(root + "/")), key=lambda p: int(p.rsplit("/", 1)[1]))


def test_rods_are_drawn_with_the_beam_shape_functions(page):
    model, data, _, commands = page
    _, tracks = _tracks(commands)
    bows = []
    for m in viz.mode_motions(model, data, [1, 3]):
        for (limb, rod), s in viz.rod_samples(model).items():
            segments = _segments(tracks, f"/meshcat/modes/{m.label}/rods/limb{limb}_{rod}")
            assert len(segments) == len(s) - 1 >= (4 if rod == "AB" else 10)
            x0 = m.rod_points[(limb, rod)]
            u = m.amplitude * rod_displacements(model, data, data.modes[:, m.number - 1], limb, rod, s)[:, :3, 0]
            mids = np.array([tracks[p][".position"][PEAK] for p in segments])
            assert np.abs(mids - 0.5 * ((x0 + u)[:-1] + (x0 + u)[1:])).max() < 1e-9
            # segment lengths follow the deformed chords (scale along the cylinder axis)
            lengths = np.array([tracks[p][".scale"][PEAK][1] for p in segments])
            assert np.allclose(lengths, np.linalg.norm(np.diff(x0 + u, axis=0), axis=1), atol=1e-12)
            # one element per rod: straight lines between nodes would lie on the chord of the displaced ends
            a, chord = x0[0] + u[0], (x0[-1] + u[-1]) - (x0[0] + u[0])
            off = mids - a - np.outer((mids - a) @ chord / (chord @ chord), chord)
            bows.append(np.linalg.norm(off, axis=1).max())
    assert max(bows) > 5e-3  # rods bend by up to 7.8 mm (mode 3) at the drawn amplitude of 0.16 m


def test_platform_moves_rigidly_and_carries_the_rods(page):
    model, data, _, commands = page
    _, tracks = _tracks(commands)
    for m in viz.mode_motions(model, data, [1, 3]):
        path = f"/meshcat/modes/{m.label}/platform"
        inner = _static_transform(commands, path + "/plate")
        corners = np.array([model.parameters.corner(limb) for limb in (1, 2, 3, 4)])
        k = m.number - 1
        expected = data.geometry.origin + corners @ data.geometry.rotation.T + \
            m.amplitude * platform_displacements(model, data, data.modes[:, k], corners)[:, :, 0]
        T = _placement(tracks[path], PEAK) @ inner
        drawn = corners @ T[:3, :3].T + T[:3, 3]
        assert np.abs(drawn - expected).max() < 1e-9
        ends = np.array([m.rod_points[(limb, "AB")][0] + m.rod_displacements[(limb, "AB")][0] for limb in (1, 2, 3, 4)])
        assert np.abs(ends - drawn).max() < 1e-9  # the rods stay attached to the platform corners
        assert np.linalg.norm(m.platform_translation) + np.linalg.norm(m.platform_rotation) > 1e-3


def test_feet_stay_fixed_and_the_motion_loops(page):
    model, data, _, commands = page
    anim, tracks = _tracks(commands)
    assert anim["options"]["repetitions"] == float("inf") and anim["options"]["play"] is True
    for path, tr in tracks.items():
        pos = tr[".position"]
        assert np.allclose(pos[0], pos[-1], atol=1e-12)  # seamless loop
        assert np.allclose(pos[0], pos[viz.KEYFRAMES_PER_PERIOD // 2], atol=1e-12)  # sin = 0 at half period
        if path.endswith("_D"):
            assert np.abs(pos - pos[0]).max() == 0.0
    moving = [np.abs(tr[".position"] - tr[".position"][0]).max() for tr in tracks.values()]
    assert max(moving) > 0.1 * viz.robot_size(data.geometry) * 0.9
    visible = {c["path"]: c["value"] for c in commands
               if c["type"] == "set_property" and c["property"] == "visible" and "/modes/" in c["path"]}
    labels = [m.label for m in viz.mode_motions(model, data, [1, 3])]
    assert visible == {f"/meshcat/modes/{labels[0]}": True, f"/meshcat/modes/{labels[1]}": False}


def test_amplitude_is_a_fraction_of_the_robot_size():
    model, data = _posed("paper2")
    size = viz.robot_size(data.geometry)
    assert size == pytest.approx(2 * (0.27 + 0.54546 * np.cos(np.pi / 4)), abs=1e-4)
    (m,) = viz.mode_motions(model, data, [2])
    assert m.peak_displacement == pytest.approx(viz.DEFAULT_FRACTION * size, rel=1e-12)
    (m3,) = viz.mode_motions(model, data, [2], scale=3.0)
    assert m3.peak_displacement == pytest.approx(3 * viz.DEFAULT_FRACTION * size, rel=1e-12)


def test_compliant_feet_move():
    model, data = _posed(effects=[FootCompliance(2.0e5, 2.0e5)])
    (m,) = viz.mode_motions(model, data, [1])
    assert max(np.linalg.norm(m.rod_displacements[(limb, "CD")][-1]) for limb in (1, 2, 3, 4)) > 1e-3


def test_platform_motion_is_the_linear_rigid_field():
    rng = np.random.default_rng(3)
    for _ in range(5):
        theta = rng.normal(size=3) * 0.4
        Q = viz.platform_frame(theta)
        R, k = viz.platform_motion(theta, Q)
        L = R @ np.diag(k) @ Q.T  # outer node (rotation R Q, stretch k) times inner node Q^T
        t1, t2, t3 = theta
        assert np.allclose(L, np.eye(3) + np.array([[0, -t3, t2], [t3, 0, -t1], [-t2, t1, 0]]), atol=1e-12)
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-12) and np.linalg.det(R) == pytest.approx(1.0)
    R, k = viz.platform_motion(np.zeros(3), viz.platform_frame(np.zeros(3)))
    assert np.allclose(R, np.eye(3)) and np.allclose(k, 1.0)


def test_segment_transform():
    rest = viz.rotation_between([0, 1, 0], [1, 0, 0])
    T, length = viz.segment_transform([0, 0, 0], [0.3, 0.0, 0.4], rest)
    assert length == pytest.approx(0.5)
    assert np.allclose(T[:3, 1], [0.6, 0.0, 0.8]) and np.allclose(T[:3, 3], [0.15, 0.0, 0.2])
    with pytest.raises(ValueError, match="opposite"):
        viz.rotation_between([1, 0, 0], [-1, 0, 0])


@pytest.mark.parametrize("modes, message", [
    ([], "no mode to animate"),
    ([0], r"mode 0 does not exist: the model has 66 modes \(1..66\)"),
    ([67], r"mode 67 does not exist: the model has 66 modes"),
    ([2, 2], "mode 2 is listed twice"),
    ([1.5], "mode number must be an integer, got 1.5"),
])
def test_bad_mode_numbers(modes, message):
    model, data = _posed()
    with pytest.raises(SrrrPinError, match=message):
        viz.mode_motions(model, data, modes)


@pytest.mark.parametrize("scale", [0.0, -2.0, float("nan"), float("inf"), "big"])
def test_bad_scale(scale):
    model, data = _posed()
    with pytest.raises(SrrrPinError, match="scale must be a positive"):
        viz.mode_motions(model, data, [1], scale=scale)


def test_pose_must_be_set():
    model = build_model(elements_per_rod=1)
    with pytest.raises(SrrrPinError, match="set a pose first"):
        viz.mode_motions(model, model.createData(), [1])


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_cli_writes_the_page(tmp_path, capsys):
    out = tmp_path / "modes.html"
    code, _, err = run(capsys, "animate", "--pose", "paper2", "--mode", "1", "2", "--elements", "1",
                       "--scale", "2", "--out", str(out))
    assert code == 0 and f"wrote {out}" in err and "mode 1 2:" in err
    html = out.read_text()
    assert "<title>srrr-pin: paper2, modes 1, 2</title>" in html
    commands = viz.page_commands(html)
    labels = {c["path"].split("/")[3] for c in commands if c["path"].startswith("/meshcat/modes/")}
    assert len(labels) == 2 and all(re.fullmatch(r"mode [12] \(7\d\.\d\d Hz\)", x) for x in labels)


@pytest.mark.parametrize("args, message", [
    (["--mode", "0"], r"--mode: mode 0 does not exist: the model has 66 modes \(1..66\)"),
    (["--mode", "1", "67"], r"--mode: mode 67 does not exist"),
    (["--mode", "3", "3"], "--mode: mode 3 is listed twice"),
    (["--scale", "0"], "--scale: scale must be a positive finite number, got 0.0"),
    (["--scale", "nan"], "--scale: scale must be a positive finite number"),
    (["--out", "/nonexistent-dir/x.html"], "folder /nonexistent-dir does not exist"),
    (["--out", None], r"give --out FILE.html \(a static page\) or --serve"),
    (["--model", "/nonexistent/model.json"], "model.json: file not found"),
])
def test_cli_bad_input_is_a_clear_error(tmp_path, capsys, args, message):
    args = list(args)
    if "--out" not in args:
        args += ["--out", str(tmp_path / "x.html")]
    if args[-1] is None:
        args = args[:-2]
    code, _, err = run(capsys, "animate", "--elements", "1", *args)
    assert code == 2 and err.startswith("srrr-pin: error: ")
    assert re.search(message, err), err
    assert not (tmp_path / "x.html").exists()


def test_cli_mode_must_be_an_integer(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["animate", "--mode", "one", "--out", "x.html"])
    assert exc.value.code == 2 and "invalid int value: 'one'" in capsys.readouterr().err


def test_serve_builds_the_live_scene():
    model, data = _posed()
    vis = viz.serve(model, data, [1, 2], block=False)
    try:
        with urllib.request.urlopen(vis.url(), timeout=10) as r:
            assert r.status == 200 and b"MeshCat" in r.read()
        commands = viz.page_commands(vis.static_html())  # the server's scene tree
        paths = {c["path"] for c in commands if c["type"] == "set_object"}
        assert sum(p.startswith("/meshcat/undeformed/visuals/") for p in paths) == 13
        assert sum("/rods/" in p for p in paths) == 2 * sum(len(s) - 1 for s in viz.rod_samples(model).values())
        assert any(c["type"] == "set_animation" for c in commands)
    finally:
        viz.close_visualizer(vis)
    assert vis.window.server_proc.poll() is not None  # the server subprocess is gone


def test_cli_serve_runs_until_interrupted(tmp_path, capsys, monkeypatch):
    seen = {}

    def interrupt():
        out = capsys.readouterr().out
        seen["url"] = re.search(r"meshcat: (http://\S+)", out).group(1)
        with urllib.request.urlopen(seen["url"], timeout=10) as r:
            seen["status"] = r.status
        raise KeyboardInterrupt

    monkeypatch.setattr(viz.scene, "_wait_until_interrupted", interrupt)
    page = tmp_path / "live.html"
    assert main(["animate", "--serve", "--elements", "1", "--mode", "2", "--out", str(page)]) == 0
    assert seen["status"] == 200
    assert any("/modes/mode 2 (" in c["path"] for c in viz.page_commands(page.read_text()))
    with pytest.raises(OSError):  # stopped: nothing listens there any more
        urllib.request.urlopen(seen["url"], timeout=5)


def test_a_hung_chromium_is_killed_and_retried(tmp_path, monkeypatch):
    """A stand-in chromium that hangs on its first run and, with its child, is killed; the retry works."""
    fake = tmp_path / "chromium"
    fake.write_text(
        "#!/usr/bin/env python3\n"
        "import pathlib, subprocess, sys, time\n"
        "marker = pathlib.Path(sys.argv[0]).with_name('ran-once')\n"
        "png = next(a.split('=', 1)[1] for a in sys.argv if a.startswith('--screenshot='))\n"
        "if not marker.exists():\n"
        "    marker.write_text('1')\n"
        "    child = subprocess.Popen(['sleep', '300'])  # a renderer that would outlive a plain kill\n"
        "    pathlib.Path(sys.argv[0]).with_name('child.pid').write_text(str(child.pid))\n"
        "    time.sleep(300)\n"
        "pathlib.Path(png).write_bytes(b'png')\n")
    fake.chmod(0o755)
    monkeypatch.setenv("SRRR_PIN_CHROMIUM", str(fake))
    out = viz.render_png(str(tmp_path / "page.html"), tmp_path / "shot.png", timeout_s=3, attempts=2)
    assert out.read_bytes() == b"png"
    child = int((tmp_path / "child.pid").read_text())
    for _ in range(50):  # killed: gone, or a zombie until something reaps it
        stat = Path(f"/proc/{child}/stat")
        if not stat.exists() or stat.read_text().rpartition(")")[2].split()[0] == "Z":
            break
        time.sleep(0.1)
    else:
        os.kill(child, 9)
        pytest.fail("the hung run's child process survived")
    (tmp_path / "ran-once").unlink()
    with pytest.raises(RuntimeError, match=r"chromium hung: no screenshot .* within 1 s, 1 attempts"):
        viz.render_png(str(tmp_path / "page.html"), tmp_path / "shot.png", timeout_s=1, attempts=1)
