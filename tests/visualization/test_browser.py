"""The animation page in a real browser: headless Debian chromium, software WebGL, no network.

Screenshots are compared with numpy.  ``changed`` is the fraction of pixels whose
largest channel differs by more than 40/255; ``rod_pixels`` the fraction of pixels
of the rods' orange.  Numbers seen on this machine (800 x 600): robot vs the empty
scene 0.11, mode 1 at a quarter vs three quarters of its period 0.041, a quarter vs
t = 0 0.035, mode 3 vs mode 1 0.030, the zero crossings t = 0 and t = T/2 exactly 0;
rods cover 1.4-1.7 % of the robot's picture and 0.0002 % of the empty one; playing,
three moments a third of a period apart differ by 0.013-0.036.
"""

import numpy as np
import pytest
from PIL import Image

from srrr_pin import build_model, named_pose, set_pose
from srrr_pin import visualization as viz
from srrr_pin.cli import main

T = viz.DISPLAY_PERIOD_S


def changed(a, b) -> float:
    """Fraction of pixels whose largest channel differs by more than 40 (of 255)."""
    return float((np.abs(a - b).max(axis=2) > 40).mean())


def rod_pixels(a) -> float:
    """Fraction of pixels in the rods' orange (red well above blue, r > g > b)."""
    r, g, b = a[..., 0], a[..., 1], a[..., 2]
    return float(((r - b > 80) & (r > g) & (g > b)).mean())


@pytest.fixture(scope="module")
def pages(tmp_path_factory):
    viz.find_chromium()  # fails with the install hint when chromium is missing
    folder = tmp_path_factory.mktemp("browser")
    assert main(["animate", "--pose", "paper1", "--mode", "1", "3", "--elements", "2",
                 "--out", str(folder / "modes.html")]) == 0
    (folder / "empty.html").write_text(viz.empty_scene_html())
    return folder


def shot(url, png, **kwargs) -> np.ndarray:
    viz.render_png(str(url), png, **kwargs)
    image = np.asarray(Image.open(png).convert("RGB")).astype(int)
    assert image.shape[2] == 3 and image.std() > 1.0  # a real picture, not a blank page
    return image


def test_page_shows_the_robot_and_its_motion(pages, tmp_path):
    page = pages / "modes.html"
    empty = shot(pages / "empty.html", tmp_path / "empty.png", budget_ms=1000)
    quarter = shot(f"{page}#t={T / 4}", tmp_path / "quarter.png", budget_ms=1000)
    three_quarters = shot(f"{page}#t={3 * T / 4}", tmp_path / "three_quarters.png", budget_ms=1000)
    zero = shot(f"{page}#t=0", tmp_path / "zero.png", budget_ms=1000)
    half = shot(f"{page}#t={T / 2}", tmp_path / "half.png", budget_ms=1000)
    mode3 = shot(f"{page}#mode=3&t={T / 4}", tmp_path / "mode3.png", budget_ms=1000)

    assert rod_pixels(empty) < 5e-4
    for image in (quarter, three_quarters, zero, mode3):
        assert rod_pixels(image) > 8e-3  # seen: 1.4-1.7 %
    assert changed(quarter, empty) > 0.05  # seen: 0.11
    assert changed(quarter, three_quarters) > 0.02  # the two extremes of the oscillation; seen 0.041
    assert changed(quarter, zero) > 0.015  # seen: 0.035
    assert changed(quarter, mode3) > 0.015  # another mode shape; seen: 0.030
    # both zero crossings show the undeformed robot; seen: 0.  This also proves the fragment was applied
    # (a page still playing would show two random moments)
    assert changed(zero, half) < 1e-3


def test_page_plays_in_a_loop(pages, tmp_path):
    """Without a fragment the animation runs: three moments a third of a period apart cannot all look alike."""
    page = pages / "modes.html"
    budgets = (500, 500 + 1000 * T / 3, 500 + 2000 * T / 3)
    images = [shot(page, tmp_path / f"play{i}.png", width=400, height=300, budget_ms=int(b))
              for i, b in enumerate(budgets)]
    assert all(rod_pixels(a) > 8e-3 for a in images)
    diffs = [changed(images[i], images[j]) for i, j in ((0, 1), (1, 2), (0, 2))]
    assert max(diffs) > 0.01, diffs  # seen: largest 0.036


def test_live_server_page(tmp_path):
    """``--serve``: the browser gets the scene from the meshcat server over its websocket."""
    model = build_model(elements_per_rod=1)
    data = model.createData()
    set_pose(model, data, named_pose("paper2"))
    vis = viz.serve(model, data, [1], block=False)
    try:
        live = shot(vis.url(), tmp_path / "live.png", budget_ms=1000)
    finally:
        viz.close_visualizer(vis)
    assert rod_pixels(live) > 8e-3
