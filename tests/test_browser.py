"""The quickstart's viewer.html in a real browser: headless Chromium (Debian's package) via selenium.

The page is opened from a file with the network emulated offline; the test waits until the
scene is drawn, then compares screenshots with parts of the scene hidden: the pixels that
change when the robot is hidden are the robot, those that change when the paths are hidden
are the paths. It asserts that the robot covers a good part of the picture where its links
project, that the actual path's colour is on screen where the path is, and that the page
loaded nothing from the network.

The gallery (issue #19): one scene per paper method and the quickstart (:data:`GALLERY`, short
runs), each checked the same way — the robot covers 3-60 % of the frame, the actual path shows
in its colour, the controller's stiffness ellipsoids are drawn — and photographed into a
temporary folder. ``make gallery`` (``IMPCTL_GALLERY_OUT=docs/gallery``) writes the README's
pictures instead; the plain test run never rewrites committed files.

Skipped when Chromium, chromedriver or selenium is missing, except under CI (``CI`` set),
where it fails: ``.ci/run`` installs Chromium.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from impctl.viz import viewer as viz_viewer

ROOT = Path(__file__).resolve().parents[1]
# IMPCTL_CHROMIUM / IMPCTL_CHROMEDRIVER point at other binaries (Debian's packages by default)
CHROMIUM = os.environ.get("IMPCTL_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
CHROMEDRIVER = os.environ.get("IMPCTL_CHROMEDRIVER") or shutil.which("chromedriver") or "/usr/bin/chromedriver"
FLAGS = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader", "--disable-gpu",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--no-first-run",
         "--window-size=1000,893", "--hide-scrollbars", "--force-device-scale-factor=1"]
# (headless Chromium's window of 1000 x 893 px holds a 1000 x 750 px page: the gallery's 4:3 pictures)
READY_TIMEOUT_S = 120.0


def _require(ok: bool, what: str) -> None:
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{what}; CI must provide it (.ci/run installs chromium and chromium-driver)")
    pytest.skip(f"{what}; install with: apt-get install -y chromium chromium-driver")


@pytest.fixture(scope="module")
def driver():
    _require(os.path.isfile(CHROMIUM) and os.access(CHROMIUM, os.X_OK), f"no Chromium at {CHROMIUM}")
    _require(os.path.isfile(CHROMEDRIVER) and os.access(CHROMEDRIVER, os.X_OK),
             f"no chromedriver at {CHROMEDRIVER}")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        _require(False, "selenium is not installed (it is in the dev extra)")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in FLAGS:
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    # an explicit driver path: selenium never runs its manager (which would download a browser)
    drv = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    drv.set_script_timeout(30)
    try:
        yield drv
    finally:
        drv.quit()


@dataclass(frozen=True)
class GalleryScene:
    """One gallery picture: a bundled scenario, shortened by ``overrides`` (--set KEY=VALUE), shown
    at ``seek_s`` of its default (last) trial."""

    name: str
    scenario: str
    overrides: tuple[str, ...]
    seek_s: float


GALLERY = (
    GalleryScene("quickstart", "quickstart", (), 0.0),  # checked and photographed by the quickstart test
    GalleryScene("li_ge", "li_ge_contact", ("learner.trials=2",), 0.7),
    GalleryScene("jung_hsia", "jung_hsia_wall", ("simulation.duration_s=4",), 3.0),
    GalleryScene("duan", "duan_doll_box", ("simulation.duration_s=13",), 12.5),
    GalleryScene("huang_chien", "huang_chien_contact", ("simulation.duration_s=2",), 1.2),
    GalleryScene("roveda", "ur10_force_tracking", ("learner.trials=1",), 5.0),
)
QUICKSTART_PICTURE_S = 1.2
ROBOT_COVERAGE = (0.03, 0.60)  # fraction of the frame (the canvas) the robot covers
MIN_PATH_PIXELS = 40  # pixels of the actual path, in its colour, that hiding it uncovers


@pytest.fixture(scope="module")
def gallery_runs(tmp_path_factory) -> dict[str, Path]:
    """Each gallery scene run once (viewer on, plots off) into its own results folder."""
    from impctl.cli import main

    base = tmp_path_factory.mktemp("gallery_runs")
    out = {}
    for scene in GALLERY:
        folder = base / scene.name
        args = ["run", scene.scenario, "--out", str(folder), "--set", "outputs.plots=false",
                "--set", "outputs.viewer=true"]
        for item in scene.overrides:
            args += ["--set", item]
        assert main(args) == 0, scene
        assert (folder / "viewer.html").is_file()
        out[scene.name] = folder
    return out


@pytest.fixture(scope="module")
def quickstart_dir(gallery_runs):
    return gallery_runs["quickstart"]


def _network(*, offline: bool) -> dict:
    return {"offline": offline, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1}


def _shot(drv) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(drv.get_screenshot_as_png())).convert("RGB")).astype(int)


def _set_visible(drv, paths, visible: bool) -> None:
    drv.execute_script(
        "for (const p of arguments[0]) viewer.handle_command("
        "{type: 'set_property', path: p, property: 'visible', value: arguments[1]});"
        "viewer.set_dirty();", list(paths), visible)


def _seek(drv, t: float) -> None:
    drv.execute_script("viewer.animator.pause(); viewer.animator.seek(arguments[0]); viewer.set_dirty();", t)


def _settled_shot(drv) -> np.ndarray:
    # two animation frames let the viewer render the change before the capture
    drv.execute_async_script(
        "const done = arguments[0]; requestAnimationFrame(() => requestAnimationFrame(done));")
    return _shot(drv)


def _changed(a: np.ndarray, b: np.ndarray, threshold: int = 40) -> np.ndarray:
    return np.abs(a - b).max(axis=2) > threshold


def _project(drv, paths) -> list:
    """Screen pixels (x, y) of the world origins of scene nodes, via the page's own camera."""
    return drv.execute_script("""
        const V = viewer.camera.position.constructor;  // THREE.Vector3, reached through the camera
        const w = viewer.renderer.domElement.clientWidth, h = viewer.renderer.domElement.clientHeight;
        viewer.scene.updateMatrixWorld(true);
        return arguments[0].map((p) => {
          const node = viewer.scene_tree.find(p.split('/').filter((s) => s.length));
          const v = new V(); node.object.getWorldPosition(v); v.project(viewer.camera);
          return [(v.x + 1) / 2 * w, (1 - v.y) / 2 * h, v.z];
        });""", list(paths))


def test_quickstart_viewer_draws_robot_and_path_offline(driver, quickstart_dir):
    page = quickstart_dir / "viewer.html"
    html = page.read_text(encoding="utf-8")
    assert "<script src" not in html.lower()
    summary = json.loads((quickstart_dir / "summary.json").read_text())

    driver.execute_cdp_cmd("Network.enable", {})
    driver.execute_cdp_cmd("Network.emulateNetworkConditions",
                           _network(offline=True))
    t0 = time.monotonic()
    driver.get(page.as_uri())
    state = None
    while time.monotonic() - t0 < READY_TIMEOUT_S:
        state = driver.execute_script(
            "return window.impctl ? [window.impctl.ready, window.impctl.error] : null")
        if state and (state[0] or state[1]):
            break
        time.sleep(0.2)
    load_s = time.monotonic() - t0
    assert state and state[0] and not state[1], f"page not ready after {load_s:.1f} s: {state}"
    # the animation plays on load; pause it first (software rendering keeps the page busy)
    duration = driver.execute_script("viewer.animator.pause(); return viewer.animator.duration")

    # nothing was fetched from the network: every resource is inline (data: / blob:)
    resources = driver.execute_script("return performance.getEntriesByType('resource').map((e) => e.name)")
    assert all(r.startswith(("data:", "blob:")) for r in resources), resources
    severe = [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]
    assert not severe, severe

    data = driver.execute_script("return window.impctl.data")
    trial = data["trials"][0]
    # playback at real time: the animation lasts as long as the recording
    assert duration == pytest.approx(summary["metrics"]["duration_s"], abs=2.0 / data["fps"])
    assert duration == pytest.approx(trial["duration_s"], abs=1e-3)

    node = "/meshcat/" + trial["node"]
    ellipsoids = [node + "/ellipsoids", "/meshcat/stiffness_at_tool"]
    paths = [node + "/actual_path", node + "/desired_path"]
    robot = data["robot_node"]

    _seek(driver, 0.0)
    full = _settled_shot(driver)
    _set_visible(driver, ellipsoids, False)
    scene = _settled_shot(driver)
    _set_visible(driver, [robot], False)
    no_robot = _settled_shot(driver)
    _set_visible(driver, [robot], True)
    _set_visible(driver, paths, False)
    no_path = _settled_shot(driver)
    _set_visible(driver, paths + ellipsoids, True)

    # the 3-D view; the legend is below it
    w, h = driver.execute_script("const e = viewer.renderer.domElement; return [e.clientWidth, e.clientHeight]")
    full, scene, no_robot, no_path = (img[:h, :w] for img in (full, scene, no_robot, no_path))
    robot_px = _changed(scene, no_robot, threshold=12)
    path_px = _changed(scene, no_path)
    # the robot covers a good part of the picture, without filling it (#19: 3-60 % of the frame) ...
    lo, hi = ROBOT_COVERAGE
    assert lo <= robot_px.mean() <= hi, f"robot covers {robot_px.mean():.2%} of the screenshot"
    # ... where its links stand: robot pixels around the projection of most link origins
    links = driver.execute_script(
        "return Object.keys(viewer.scene_tree.find(arguments[0].split('/').filter((s) => s.length))"
        ".children.visuals.children)", robot)
    pts = _project(driver, [f"{robot}/visuals/{name}" for name in links])
    near = 0
    onscreen = [(x, y) for x, y, z in pts if 0 <= x < w and 0 <= y < h and -1 < z < 1]
    for x, y in onscreen:
        x0, x1, y0, y1 = int(max(x - 30, 0)), int(min(x + 30, w)), int(max(y - 30, 0)), int(min(y + 30, h))
        near += robot_px[y0:y1, x0:x1].mean() > 0.2
    assert len(onscreen) >= 4 and near >= 0.6 * len(onscreen), (pts, near)
    # the path is drawn, in its colour, where the recorded tool path projects
    assert path_px.sum() >= 30, f"only {path_px.sum()} path pixels"
    color = np.array([(data["colors"]["actual"] >> s) & 0xFF for s in (16, 8, 0)])
    red = np.abs(scene - color).max(axis=2) <= 40
    assert (red & path_px).sum() >= 15, f"{(red & path_px).sum()} pixels of the actual path's colour"
    ys, xs = np.nonzero(red & path_px)
    start = _project_point(driver, summary_start_m(quickstart_dir))
    assert np.min(np.hypot(xs - start[0], ys - start[1])) < 25, "path pixels are not at the tool's start"
    if trial["n_ellipsoids"]:
        assert _changed(full, scene).sum() > 200, "stiffness ellipsoids were not drawn"

    # the animation replays the recorded motion: the wrist moves with the tool
    before = driver.execute_script(_WORLD_POSITION, f"{robot}/visuals/{links[-1]}")
    _seek(driver, duration)
    after = driver.execute_script(_WORLD_POSITION, f"{robot}/visuals/{links[-1]}")
    recorded = _recorded_tool_motion(quickstart_dir)
    assert np.linalg.norm(np.subtract(after, before)) == pytest.approx(recorded, rel=0.05, abs=1e-3)

    # the gallery's picture: pressing the wall (the force arrow), the rest of the path below the tool
    _seek(driver, QUICKSTART_PICTURE_S)
    picture = _settled_shot(driver)
    _save_gallery_picture(picture, quickstart_dir / "gallery_quickstart.png")
    if os.environ.get("IMPCTL_GALLERY_OUT"):
        _save_gallery_picture(picture, ROOT / os.environ["IMPCTL_GALLERY_OUT"] / "quickstart.png")


_WORLD_POSITION = """
    const V = viewer.camera.position.constructor;
    viewer.scene.updateMatrixWorld(true);
    const node = viewer.scene_tree.find(arguments[0].split('/').filter((s) => s.length));
    const v = new V(); node.object.getWorldPosition(v);
    return [v.x, -v.z, v.y];  // three.js (y-up) back to z-up world coordinates
"""


def summary_start_m(out: Path) -> list[float]:
    from impctl.trajectory import load_trajectories

    traj = next(iter(load_trajectories(out / "trajectory.npz").values()))
    return [float(x) for x in traj.tool_position[0]]


def _recorded_tool_motion(out: Path) -> float:
    from impctl.trajectory import load_trajectories

    traj = next(iter(load_trajectories(out / "trajectory.npz").values()))
    return float(np.linalg.norm(traj.tool_position[-1] - traj.tool_position[0]))


def _project_point(drv, p) -> tuple[float, float]:
    x, y, _ = drv.execute_script("""
        const V = viewer.camera.position.constructor;
        const w = viewer.renderer.domElement.clientWidth, h = viewer.renderer.domElement.clientHeight;
        const v = new V(arguments[0][0], arguments[0][2], -arguments[0][1]).project(viewer.camera);
        return [(v.x + 1) / 2 * w, (1 - v.y) / 2 * h, v.z];""", list(p))
    return x, y


def test_live_server_page_draws_the_robot(driver):
    """``impctl view``'s server: the page from 127.0.0.1 receives the scene over its websocket."""
    from test_viewer import PLANE, planar_run

    robot, traj = planar_run()
    url = viz_viewer.serve_viewer(robot, {"": traj}, PLANE)
    try:
        driver.execute_cdp_cmd("Network.emulateNetworkConditions",
                               _network(offline=False))
        driver.get(url)
        # the server replays its scene tree over the websocket; wait until the messages stop coming
        t0, last, since = time.monotonic(), -1, time.monotonic()
        while time.monotonic() - t0 < 60:
            time.sleep(0.25)
            n = driver.execute_script("viewer.animator.pause(); return viewer.num_messages_received")
            if n != last:
                last, since = n, time.monotonic()
            elif n > 0 and time.monotonic() - since > 1.0:
                break
        assert last > 10, f"the live page received {last} messages"
        links = driver.execute_script(
            "return Object.keys(viewer.scene_tree.find(['meshcat', 'robot', 'visuals']).children)")
        _, visual = robot.geometry_models()
        assert sorted(links) == sorted(g.name for g in visual.geometryObjects)
        shot = _settled_shot(driver)
        _set_visible(driver, ["/meshcat/robot"], False)
        assert _changed(shot, _settled_shot(driver)).sum() > 300, "the live page does not draw the robot"
    finally:
        url.close()


def test_trial_selector_switches_paths_and_animation(driver, tmp_path):
    """A learning run's page: the selector shows one trial's paths and plays its own animation."""
    from test_viewer import PLANE, planar_run

    robot, long_run = planar_run(duration=0.8)
    _, short_run = planar_run(goal_x=0.25, duration=0.5, wall=False)
    page = viz_viewer.write_viewer_html(tmp_path / "viewer.html", robot,
                                        {"trial_001": short_run, "trial_005": long_run},
                                        environment=PLANE, labels={"trial_005": "trial 5 (best)"})
    driver.execute_cdp_cmd("Network.emulateNetworkConditions", _network(offline=True))
    driver.get(page.as_uri())
    t0 = time.monotonic()
    while time.monotonic() - t0 < READY_TIMEOUT_S:
        if driver.execute_script("return window.impctl && (window.impctl.ready || window.impctl.error)"):
            break
        time.sleep(0.2)
    state = driver.execute_script("viewer.animator.pause(); const s = window.impctl;"
                                  "return [s.error, s.trial, viewer.animator.duration];")
    assert state[0] is None and state[1] == "trial_005"  # the last trial is shown first
    assert state[2] == pytest.approx(long_run.t[-1], abs=1e-3)
    options = driver.execute_script(
        "return [...document.querySelectorAll('#impctl-trial option')].map((o) => o.textContent)")
    assert options == ["trial 1", "trial 5 (best)"]

    def visible():
        return driver.execute_script(
            "return ['trial_001', 'trial_005'].map((k) => viewer.scene_tree.find(['meshcat', 'trials', k])"
            ".object.visible)")

    assert visible() == [False, True]
    driver.execute_script("const s = document.getElementById('impctl-trial'); s.value = 'trial_001';"
                          "s.dispatchEvent(new Event('change')); viewer.animator.pause();")
    assert visible() == [True, False]
    duration = driver.execute_script("return viewer.animator.duration")
    assert duration == pytest.approx(short_run.t[-1], abs=1e-3)


def _open_page(drv, page: Path) -> float:
    drv.execute_cdp_cmd("Network.emulateNetworkConditions", _network(offline=True))
    t0 = time.monotonic()
    drv.get(page.as_uri())
    state = None
    while time.monotonic() - t0 < READY_TIMEOUT_S:
        state = drv.execute_script("return window.impctl ? [window.impctl.ready, window.impctl.error] : null")
        if state and (state[0] or state[1]):
            break
        time.sleep(0.2)
    assert state and state[0] and not state[1], f"{page}: not ready after {time.monotonic() - t0:.1f} s: {state}"
    drv.execute_script("viewer.animator.pause();")
    return time.monotonic() - t0


def _red_dominant(img: np.ndarray, margin: int = 40) -> np.ndarray:
    """Pixels whose red channel exceeds green and blue by ``margin``: the actual path's colour
    (0xD62728), also where it shows through the translucent surface."""
    return img[..., 0] - np.maximum(img[..., 1], img[..., 2]) > margin


@pytest.mark.parametrize("scene", GALLERY[1:], ids=[s.name for s in GALLERY[1:]])
def test_gallery_scene_frames_robot_path_and_ellipsoids(driver, gallery_runs, scene, tmp_path):
    """#19: every gallery scene opens with the robot covering 3-60 % of the frame, the actual path
    visible in its colour and the controller's stiffness ellipsoids drawn; its picture is taken."""
    folder = gallery_runs[scene.name]
    _open_page(driver, folder / "viewer.html")
    canvas = driver.execute_script("const e = viewer.renderer.domElement; return [e.clientWidth, e.clientHeight]")
    page_h = driver.execute_script("return window.innerHeight")
    assert canvas[1] >= 0.7 * page_h, (canvas, page_h)  # the legend below takes at most 30 %
    data = driver.execute_script("return window.impctl.data")
    trial = next(t for t in data["trials"] if t["key"] == data["default_trial"])
    node = "/meshcat/" + trial["node"]
    ellipsoids = [node + "/ellipsoids", "/meshcat/stiffness_at_tool"]
    robot = data["robot_node"]
    _seek(driver, min(scene.seek_s, trial["duration_s"]))
    full = _settled_shot(driver)
    h, w = canvas[1], canvas[0]  # the 3-D view (the legend is below it, outside the frame)
    _set_visible(driver, ellipsoids, False)
    bare = _settled_shot(driver)
    _set_visible(driver, [robot], False)
    no_robot = _settled_shot(driver)
    _set_visible(driver, [robot], True)
    _set_visible(driver, [node + "/actual_path"], False)
    no_path = _settled_shot(driver)
    _set_visible(driver, [node + "/actual_path"] + ellipsoids, True)
    full_view, bare, no_robot, no_path = (img[:h, :w] for img in (full, bare, no_robot, no_path))

    # a low threshold: light-grey links (the PUMA's) differ from the light background by ~30 levels;
    # the software renderer is deterministic, so unchanged pixels differ by 0
    coverage = float(_changed(bare, no_robot, threshold=12).mean())
    lo, hi = ROBOT_COVERAGE
    assert lo <= coverage <= hi, f"{scene.name}: the robot covers {coverage:.1%} of the frame"
    path_px = int((_changed(bare, no_path) & _red_dominant(bare)).sum())
    assert path_px >= MIN_PATH_PIXELS, f"{scene.name}: only {path_px} pixels of the actual path show"
    assert trial["n_ellipsoids"] > 0, f"{scene.name}: no stiffness ellipsoids ({data.get('notes')})"
    assert _changed(full_view, bare).sum() > 200, f"{scene.name}: the ellipsoids are not on screen"
    assert data["ellipsoid_scale_n"] > 0  # the legend states the scale (c, N)
    legend = driver.find_element("id", "impctl-panel").text
    assert f"c = {data['ellipsoid_scale_n']:.4g} N" in legend

    _save_gallery_picture(full, tmp_path / f"{scene.name}.png")
    target = os.environ.get("IMPCTL_GALLERY_OUT")
    if target:
        _save_gallery_picture(full, ROOT / target / f"{scene.name}.png")
    print(f"gallery {scene.name}: robot {coverage:.1%} of the frame, {path_px} actual-path pixels, "
          f"{trial['n_ellipsoids']} ellipsoids")


def _save_gallery_picture(shot: np.ndarray, target: Path) -> None:
    from PIL import Image

    img = Image.fromarray(shot.astype(np.uint8))
    img = img.quantize(colors=256, method=Image.Quantize.FASTOCTREE, dither=Image.Dither.NONE)
    target.parent.mkdir(parents=True, exist_ok=True)
    img.save(target, optimize=True)
    assert target.stat().st_size < 300_000
