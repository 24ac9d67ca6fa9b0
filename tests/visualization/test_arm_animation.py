"""The hybrid robot's animation: the arm's links drawn moving rigidly with the mode, through the model's Gamma.

Each link is drawn with the exact linear field of its small rigid motion,
``x + A sin(2 pi t / T) (v + omega x (x - o))`` (rotation and stretch, as the
platform), so at the peak a point of a link lies at its rest position plus
``A link_point_map(link, point) @ phi``.
"""

import warnings

import meshcat.transformations as mtf
import numpy as np
import pytest

from srrr_pin import Pose, build_model, named_pose, set_pose
from srrr_pin import visualization as viz
from srrr_pin.arm import ArmSpec
from srrr_pin.arm.hybrid import arm_links, link_point_map, link_point_position
from srrr_pin.errors import ImplausibleInertiaWarning

PEAK = viz.KEYFRAMES_PER_PERIOD // 4  # keyframe of sin = 1
POSE = Pose("tilt", (0.03, -0.02, 0.38), (4.0, -3.0, 7.0), named_pose("paper1").feet,
            arm_q_deg=(10.0, -80.0, 95.0, -100.0, -85.0, 20.0))


@pytest.fixture(scope="module")
def page():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImplausibleInertiaWarning)
        model = build_model(elements_per_rod=1, arm=ArmSpec("ur5", mount=(0.05, -0.03, 0.012)))
    data = model.createData()
    set_pose(model, data, POSE)
    html = viz.animation_html(model, data, [1, 4])
    return model, data, viz.page_commands(html)


def _tracks(commands):
    (anim,) = [c for c in commands if c["type"] == "set_animation"]
    return {a["path"]: {t["name"]: np.array([k["value"] for k in t["keys"]]) for t in a["clip"]["tracks"]}
            for a in anim["animations"]}


def _placement(track, frame):
    x, y, z, w = track[".quaternion"][frame]
    T = mtf.quaternion_matrix([w, x, y, z])
    T[:3, :3] = T[:3, :3] * track[".scale"][frame][None, :]
    T[:3, 3] = track[".position"][frame]
    return T


def _static(commands, path):
    (cmd,) = [c for c in commands if c["type"] == "set_transform" and c["path"] == path]
    return np.array(cmd["matrix"]).reshape(4, 4).T


def _drawn_tool(model, data, m):
    phi = data.modes[:, m.number - 1]
    G = link_point_map(model, data, "tool0", np.zeros(3))
    rest = link_point_position(model, data.geometry, "tool0", np.zeros(3), POSE)
    return rest, m.amplitude * (G.values @ phi[G.cols])


def test_the_drawn_tool_point_moves_by_the_models_gamma(page):
    model, data, commands = page
    tracks = _tracks(commands)
    for m in viz.mode_motions(model, data, [1, 4]):
        rest, u = _drawn_tool(model, data, m)
        drawn = tracks[f"/meshcat/modes/{m.label}/arm/tool0"][".position"]
        assert np.abs(drawn[PEAK] - (rest + u)).max() < 1e-12
        assert np.abs(drawn[3 * PEAK] - (rest - u)).max() < 1e-12  # sin = -1
        assert np.linalg.norm(u) > 1e-2  # the arm moves visibly in these modes
        # the same point as the end of wrist_3_link's cylinder: the link's node carries it rigidly
        path = f"/meshcat/modes/{m.label}/arm/wrist_3_link"
        (link,) = [a for a in m.arm if a.name == "wrist_3_link"]
        ends = [_placement(tracks[path], PEAK) @ _static(commands, path + "/frame") @ np.append(e, 1.0)
                for e in link.segments]
        assert min(np.abs(e[:3] - (rest + u)).max() for e in ends) < 1e-12
    # the drawn cylinders (height 1 along y) run from a link's frame to the frames it carries, at rest
    (link,) = [a for a in m.arm if a.name == "forearm_link"]
    path = f"/meshcat/modes/{m.label}/arm/forearm_link"
    T = _static(commands, path) @ _static(commands, path + "/frame") @ _static(commands, path + "/frame/0")
    tips = T @ np.array([[0.0, -0.5, 0.0, 1.0], [0.0, 0.5, 0.0, 1.0]]).T
    wrist = link.placement @ np.append(link.segments[0], 1.0)
    assert np.abs(tips[:, 0] - link.placement[:, 3]).max() < 1e-12 and np.abs(tips[:, 1] - wrist).max() < 1e-12
    assert np.linalg.norm(link.segments[0]) == pytest.approx(0.39225, abs=1e-12)  # UR5 forearm


def test_the_page_has_every_arm_link(page):
    model, data, commands = page
    objects = {c["path"] for c in commands if c["type"] == "set_object"}
    for m in viz.mode_motions(model, data, [1, 4]):
        for link in arm_links(model.arm):
            assert f"/meshcat/modes/{m.label}/arm/{link}/frame/origin" in objects
        cylinders = [p for p in objects if f"/modes/{m.label}/arm/" in p and not p.endswith("/origin")]
        assert len(cylinders) == 8  # base_link .. wrist_3_link to their children (wrist_3: ee_link and tool0)


def test_the_amplitude_counts_the_arm(page):
    model, data, _ = page
    for m in viz.mode_motions(model, data, [1, 4]):
        target = viz.DEFAULT_FRACTION * viz.robot_size(data.geometry)
        _, u = _drawn_tool(model, data, m)
        assert m.peak_displacement <= target * (1 + 1e-12) and np.linalg.norm(u) <= target * (1 + 1e-12)


def test_without_an_arm_nothing_is_added():
    model = build_model(elements_per_rod=1)
    data = model.createData()
    set_pose(model, data, named_pose("paper1"))
    (m,) = viz.mode_motions(model, data, [1])
    assert m.arm == ()
