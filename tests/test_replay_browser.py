"""Replays opened in a real browser: Debian's headless Chromium, through file://, network off.

Chromium is driven through the DevTools protocol over a pipe (``--remote-debugging-pipe``: no port
is opened, no extra dependency). Each replay is opened paused at a fixed time (``#t=...``), a
screenshot is taken, then the robot (and the obstacles, and the trace) are hidden one at a time
and the screenshot is taken again: the pictures must differ noticeably, i.e. each was drawn. The
page must throw no JavaScript exception, log no console error and request nothing but file: and
data: URLs. One more test runs the plain command-line screenshot of the report.

WebGL runs on SwiftShader (software) under ``--disable-gpu``; ``--enable-unsafe-swiftshader``
opts in explicitly (without it Chromium 120+ still falls back to it but logs that the automatic
fallback is deprecated). ``--use-gl=swiftshader`` gives no WebGL at all in Chromium 156.

Skipped when /usr/bin/chromium is absent (CI installs it with .ci/install-browser.sh). Set
WOSMANIP_SCREENSHOTS=<folder> to keep the screenshots.
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import make_result
from wosmanip.replay import write_replay
from wosmanip.robot import ROBOTS_DIR, fk_lipschitz_constant, load_robot, task_distances
from wosmanip.scene import Obstacle, Scene, load_scene

CHROMIUM = Path("/usr/bin/chromium")

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not CHROMIUM.exists(),
        reason="/usr/bin/chromium is not installed (run "
        ".ci/install-browser.sh: apt-get install chromium chromium-driver)",
    ),
]

#: The flags of every launch (a fresh --user-data-dir is added per launch).
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--hide-scrollbars",
    "--mute-audio",
    "--host-resolver-rules=MAP * ~NOTFOUND",
]
WIDTH, HEIGHT = 1280, 720
TIMEOUT = 90.0  # [s] per DevTools call or page load; the CI machine has 2 busy cores

ROBOT_COLOR = (0xF2, 0x8E, 0x2B)  # wosmanip.replay's collision-geometry colour
_CONSOLE_ERRORS = ("error", "assert")


# ----------------------------------------------------------------------- DevTools client
class Chromium:
    """Headless Chromium driven through the DevTools protocol on fds 3 and 4."""

    def __init__(self, width: int = WIDTH, height: int = HEIGHT) -> None:
        self.tmp = tempfile.TemporaryDirectory(prefix="wosmanip-chromium-")
        to_browser_r, self._w = os.pipe()
        self._r, from_browser_w = os.pipe()

        def child() -> None:  # runs in the forked child: the browser reads fd 3, writes fd 4
            a = fcntl.fcntl(to_browser_r, fcntl.F_DUPFD_CLOEXEC, 10)
            b = fcntl.fcntl(from_browser_w, fcntl.F_DUPFD_CLOEXEC, 10)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.log_path = Path(self.tmp.name) / "chromium.log"
        self._log = self.log_path.open("wb")
        self.proc = subprocess.Popen(
            [
                str(CHROMIUM),
                *FLAGS,
                f"--user-data-dir={self.tmp.name}/profile",
                "--remote-debugging-pipe",
                f"--window-size={width},{height}",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=self._log,
            stderr=self._log,
            close_fds=False,
            preexec_fn=child,
        )
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._buf = b""
        self._id = 0
        self.session: str | None = None
        self.events: list[dict] = []
        target = self.call("Target.createTarget", url="about:blank", browser=True)["targetId"]
        self.session = self.call(
            "Target.attachToTarget", targetId=target, flatten=True, browser=True
        )["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.call(f"{domain}.enable")
        self.call(
            "Network.emulateNetworkConditions",
            offline=True,
            latency=0,
            downloadThroughput=-1,
            uploadThroughput=-1,
        )
        self.call(
            "Emulation.setDeviceMetricsOverride",
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
        )

    def _message(self, deadline: float) -> dict:
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"chromium did not answer in {TIMEOUT} s; log: {self.tail()}")
            ready, _, _ = select.select([self._r], [], [], left)
            if ready:
                chunk = os.read(self._r, 1 << 20)
                if not chunk:
                    raise RuntimeError(f"chromium closed the DevTools pipe; log: {self.tail()}")
                self._buf += chunk
        msg, self._buf = self._buf.split(b"\0", 1)
        return json.loads(msg)

    def tail(self) -> str:
        """The end of the browser's own log (stdout and stderr)."""
        return self.log_path.read_text(errors="replace")[-2000:]

    def call(self, method: str, *, browser: bool = False, **params) -> dict:
        self._id += 1
        msg: dict = {"id": self._id, "method": method, "params": params}
        if self.session and not browser:
            msg["sessionId"] = self.session
        os.write(self._w, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + TIMEOUT
        while True:
            m = self._message(deadline)
            if m.get("id") == self._id:
                if "error" in m:
                    raise RuntimeError(f"DevTools {method}: {m['error']}")
                return m.get("result", {})
            if "method" in m:
                self.events.append(m)

    def evaluate(self, expression: str, *, await_promise: bool = False):
        r = self.call(
            "Runtime.evaluate",
            expression=expression,
            returnByValue=True,
            awaitPromise=await_promise,
        )
        if "exceptionDetails" in r:
            raise RuntimeError(f"{expression!r} threw {r['exceptionDetails']}")
        return r["result"].get("value")

    def open_replay(self, url: str) -> None:
        # Through about:blank: a second visit to the same file with another #t= would otherwise
        # be a same-document navigation (no reload).
        self.call("Page.navigate", url="about:blank")
        self.events.clear()
        self.call("Page.navigate", url=url)
        deadline = time.monotonic() + TIMEOUT
        while not self.evaluate("!!(window.wosmanipReplay && window.wosmanipReplay.ready)"):
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f"{url} did not become ready in {TIMEOUT} s; errors: {self.errors()}"
                )
            time.sleep(0.1)
        self.frames()

    def frames(self, n: int = 4) -> None:
        """Wait for n animation frames (meshcat renders in requestAnimationFrame)."""
        self.evaluate(
            f"new Promise(function (done) {{ var k = {int(n)}; (function f() {{ if "
            "(--k <= 0) done(true); else requestAnimationFrame(f); })(); })",
            await_promise=True,
        )

    def screenshot(self, path: Path) -> np.ndarray:
        data = base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"])
        path.write_bytes(data)
        return _png(path)

    def set_visible(self, meshcat_path: list[str], visible: bool) -> None:
        self.evaluate(
            f"viewer.scene_tree.find({json.dumps(meshcat_path)}).object.visible = "
            f"{json.dumps(visible)}; viewer.set_dirty(); true"
        )
        self.frames()

    def errors(self) -> list[str]:
        """JavaScript exceptions, console errors and error log entries since the last page."""
        out = []
        for e in self.events:
            p = e.get("params", {})
            if e["method"] == "Runtime.exceptionThrown":
                d = p.get("exceptionDetails", {})
                out.append(f"exception: {d.get('exception', {}).get('description') or d}")
            elif e["method"] == "Runtime.consoleAPICalled" and p.get("type") in _CONSOLE_ERRORS:
                out.append(
                    "console.error: "
                    + " ".join(str(a.get("value", a.get("description"))) for a in p.get("args", []))
                )
            elif e["method"] == "Log.entryAdded" and p["entry"].get("level") == "error":
                out.append(f"log error: {p['entry'].get('text')}")
        return out

    def requested_urls(self) -> list[str]:
        return [
            e["params"]["request"]["url"]
            for e in self.events
            if e["method"] == "Network.requestWillBeSent"
        ]

    def close(self) -> None:
        try:
            self.call("Browser.close", browser=True)
        except (RuntimeError, TimeoutError, OSError):
            pass
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()  # only the browser this test started
            self.proc.wait()
        os.close(self._w)
        os.close(self._r)
        self._log.close()
        self.tmp.cleanup()


def _png(path: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(path) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int16)


def _changed(a: np.ndarray, b: np.ndarray, tol: int = 40) -> int:
    """Number of pixels whose colour differs by more than tol in some channel."""
    assert a.shape == b.shape
    return int(np.count_nonzero(np.abs(a - b).max(axis=2) > tol))


def _color_pixels(img: np.ndarray, rgb, tol: int = 45) -> int:
    return int(np.count_nonzero(np.abs(img - np.array(rgb)).max(axis=2) <= tol))


def _keep(path: Path) -> None:
    folder = os.environ.get("WOSMANIP_SCREENSHOTS")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        shutil.copy(path, Path(folder) / path.name)


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def replays(tmp_path_factory) -> dict[str, tuple[Path, str]]:
    """The RR replay (point obstacle, safe balls) and a Panda table-top replay, with a time."""
    folder = tmp_path_factory.mktemp("replays")
    rr = load_robot("rr")
    scene = load_scene(ROBOTS_DIR / "rr_scene.yaml")
    wp = np.linspace([-0.6, 1.4], [2.2, 0.9], 25)
    radii = task_distances(rr, scene, wp) / fk_lipschitz_constant(rr)  # certified [rad]
    rr_result = make_result(
        wp[0],
        wp[-1],
        25,
        {"robot": "rr", "scene": str(ROBOTS_DIR / "rr_scene.yaml"), "distance": "coal"},
        radii,
    )
    q0 = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    q1 = q0 + np.array([1.2, 0.5, 0.3, 0.6, 0.2, -0.4, 0.5])
    table = Scene(
        (
            Obstacle("table", "box", (0.3, 0.0, -0.03), half_extents=(0.6, 0.6, 0.03)),
            Obstacle("ball", "sphere", (0.5, 0.15, 0.2), radius=0.08),
        ),
        name="table_top",
    )
    panda_result = make_result(q0, q1, 12, {"robot": "panda"}, np.full(12, 0.05))
    return {
        "rr": (write_replay(rr_result, folder / "replay_rr.html", safe_balls=True), "1.5"),
        "panda": (write_replay(panda_result, folder / "replay_panda.html", scene=table), "1.0"),
    }


@pytest.fixture(scope="module")
def browser():
    b = Chromium()
    try:
        yield b
    finally:
        b.close()


# --------------------------------------------------------------------------------- tests
def test_software_webgl_is_available_under_disable_gpu(browser, replays):
    """Opened plainly (no #t=), the replay gets a WebGL context and loads the path's animation."""
    path, _ = replays["rr"]
    browser.open_replay(path.as_uri())
    version, renderer, lost = browser.evaluate(
        "(function () { var gl = viewer.renderer.getContext();"
        " var ext = gl.getExtension('WEBGL_debug_renderer_info');"
        " return [gl.getParameter(gl.VERSION),"
        " ext ? gl.getParameter(ext.UNMASKED_RENDERER_WEBGL) : '?', gl.isContextLost()]; })()",
    )
    assert version.startswith("WebGL") and not lost and renderer, (version, renderer)
    n_actions, duration, expected = browser.evaluate(
        "[viewer.animator.actions.length, viewer.animator.duration, wosmanipReplay.duration]",
    )
    assert n_actions == 2  # the RR arm's two moving joint frames
    assert duration == pytest.approx(expected, rel=1e-6)
    assert browser.errors() == []


# Minimum number of changed pixels (of 1280 x 720) when hiding each element, about a quarter of
# the counts measured with Chromium 156 / SwiftShader: RR robot 5771, obstacle 269, trace 7074,
# ghosts 10191; Panda robot 14714, obstacles 85186, trace 303, ghosts 12556.
_MIN_CHANGED = {
    "rr": {"robot": 1500, "obstacles": 60, "trace": 1500, "ghosts": 2500},
    "panda": {"robot": 3500, "obstacles": 20000, "trace": 75, "ghosts": 3000},
}


@pytest.mark.parametrize("which", ["rr", "panda"])
def test_replay_draws_robot_obstacles_and_trace_with_no_errors(browser, replays, tmp_path, which):
    path, t = replays[which]
    browser.open_replay(f"{path.as_uri()}#t={t}")
    shot = tmp_path / f"replay_{which}.png"
    full = browser.screenshot(shot)
    _keep(shot)
    assert full.shape == (HEIGHT, WIDTH, 3)
    assert browser.evaluate("viewer.animator.playing") is False  # #t= pauses the player
    # The player's controls are there (play / pause / reset and the time scrubber).
    labels = browser.evaluate(
        "Array.from(document.querySelectorAll('.dg .property-name'))"
        ".map(function (e) { return e.textContent; })"
    )
    assert {"play", "pause", "reset", "time"} <= set(labels), labels

    changed = {}
    for element in _MIN_CHANGED[which]:
        node = ["meshcat", "wosmanip", element]
        browser.set_visible(node, False)
        without = browser.screenshot(tmp_path / f"replay_{which}_no_{element}.png")
        browser.set_visible(node, True)
        changed[element] = _changed(full, without)
        if element == "robot":
            robot_px = (_color_pixels(full, ROBOT_COLOR), _color_pixels(without, ROBOT_COLOR))
    for element, minimum in _MIN_CHANGED[which].items():
        assert changed[element] >= minimum, (
            f"hiding the {element} changed only {changed[element]} pixels: {changed}"
        )
    # Hiding the robot removes its colour from the picture.
    assert robot_px[0] >= 300 and robot_px[0] > 5 * robot_px[1] + 100, robot_px

    assert browser.errors() == [], browser.errors()
    urls = browser.requested_urls()
    assert urls, "no request was recorded at all"
    assert all(u.split(":", 1)[0] in ("file", "data", "blob", "about") for u in urls), urls


def test_documented_command_line_screenshot(replays, tmp_path):
    """The one-line screenshot command of the report, with the console logged to stderr."""
    path, t = replays["rr"]
    png = tmp_path / "cli.png"
    cmd = [
        str(CHROMIUM),
        *FLAGS,
        f"--user-data-dir={tmp_path / 'profile'}",
        f"--window-size={WIDTH},{HEIGHT}",
        "--virtual-time-budget=10000",
        "--enable-logging=stderr",
        "--v=0",
        f"--screenshot={png}",
        f"{path.as_uri()}#t={t}",
    ]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    assert run.returncode == 0, run.stderr[-3000:]
    assert png.is_file(), run.stderr[-3000:]
    img = _png(png)
    _keep(png)
    assert img.shape == (HEIGHT, WIDTH, 3)
    assert _color_pixels(img, ROBOT_COLOR) >= 300, "the robot is not in the screenshot"
    console = [line for line in run.stderr.splitlines() if ":CONSOLE" in line]
    bad = [line for line in console if "Uncaught" in line or "Error" in line]
    assert bad == [], bad
