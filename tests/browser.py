"""Real-browser helpers for Meshcat tests: headless Debian Chromium via playwright.

The helpers drive the system Chromium (``/usr/lib/chromium/chromium``, apt
package ``chromium``; never ``playwright install``), which renders Drake's
Meshcat through WebGL on SwiftShader (CPU), fully offline. Measured facts behind
the choices here are in the docstrings below.

Typical use::

    with browser.launch() as page:
        browser.open_meshcat(page, meshcat.web_url())      # live page
        browser.wait_for_paths(page, ["/msea/robot_bubble"])
        browser.seek_replay(page, 0.25)                    # after PublishRecording
        state = browser.object_color_and_visibility(page, "/msea/robot_bubble")
        png = browser.screenshot(page, tmp_path / "frame.png")
        assert browser.count_pixels_near(png, (30, 200, 30), tolerance=40) > 0

``open_meshcat`` accepts an ``http://`` URL (a live ``Meshcat``) or a path to a
``Meshcat.StaticHtml()`` file (opened as ``file://``). Scene paths are the
``/``-separated Meshcat paths (``/drake/visualizer/...``, ``/msea/...``).

The scene tree is walked through ``viewer.scene_tree.children``; the page's own
``scene_tree.find(path)`` is never used because it silently creates the nodes it
does not find.
"""

from __future__ import annotations

import contextlib
import io
import os
import pathlib
import shutil
import tempfile
import time
import weakref
from collections.abc import Iterable, Iterator, Sequence
from urllib.parse import urlparse

import numpy as np
import pytest

#: Where the Debian ``chromium`` package puts the real browser binary. The
#: ``/usr/bin/chromium`` shell wrapper is not used: playwright needs the binary.
DEFAULT_CHROMIUM_PATH = "/usr/lib/chromium/chromium"

#: Environment variable that overrides :data:`DEFAULT_CHROMIUM_PATH`.
CHROMIUM_PATH_ENV = "MSEA_CHROMIUM"

#: Flags measured to work headless as root with software WebGL, plus flags that
#: keep the browser from touching the network on its own.
CHROMIUM_ARGS = (
    "--no-sandbox",  # required when running as root
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
)

#: Substrings of page errors that mean the page can never render; waiting for
#: the scene is pointless once one of them appears.
FATAL_PAGE_ERROR_MARKERS = ("Error creating WebGL context",)

_DEFAULT_TIMEOUT_S = 20.0
_POLL_INTERVAL_S = 0.05

# Page errors and console errors collected per page (weak keys: a closed page
# drops its record).
_PAGE_ERRORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_CONSOLE_ERRORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


class MissingScenePathsError(AssertionError):
    """The expected Meshcat scene paths did not appear before the timeout.

    Attributes:
        missing: the requested paths that were absent at the deadline.
        present: every path that was in the scene tree at the deadline.
    """

    def __init__(self, missing: Sequence[str], present: Sequence[str], timeout_s: float):
        self.missing = list(missing)
        self.present = list(present)
        super().__init__(
            f"Meshcat scene paths missing after {timeout_s:.1f} s: {self.missing}; "
            f"{len(self.present)} paths present, e.g. {self.present[:8]}"
        )


class PageError(RuntimeError):
    """The page raised an error that prevents rendering (e.g. no WebGL)."""


# ---------------------------------------------------------------------------
# Browser discovery and launch.
# ---------------------------------------------------------------------------


def find_chromium() -> str | None:
    """Returns the Chromium binary to use, or None when there is none.

    Returns:
        ``$MSEA_CHROMIUM`` if set, else :data:`DEFAULT_CHROMIUM_PATH`, provided
        the file exists and is executable; otherwise None.
    """
    candidate = os.environ.get(CHROMIUM_PATH_ENV, DEFAULT_CHROMIUM_PATH)
    if os.path.isfile(candidate) and os.access(candidate, os.X_OK):
        return candidate
    return None


def _playwright_importable() -> bool:
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return False
    return True


def require_browser() -> str:
    """Returns the Chromium path, or skips (fails under CI) the calling test.

    Without a browser the test is skipped with the reason, except when the
    environment variable ``CI`` equals ``"true"``: there a missing browser is a
    broken CI image and the test fails (``pytest.fail``).

    Returns:
        Path of the Chromium binary.
    """
    reasons = []
    chromium = find_chromium()
    if chromium is None:
        reasons.append(
            f"no Chromium at {os.environ.get(CHROMIUM_PATH_ENV, DEFAULT_CHROMIUM_PATH)}"
            " (install with .ci/install_browser.sh)"
        )
    if not _playwright_importable():
        reasons.append("python package 'playwright' is not installed")
    if reasons:
        message = "real-browser test needs a browser: " + "; ".join(reasons)
        if os.environ.get("CI") == "true":
            pytest.fail(message + " (CI=true: a missing browser is an error)")
        pytest.skip(message)
    return chromium


def _is_local_request(url: str) -> bool:
    parsed = urlparse(url)
    if parsed.scheme in ("file", "data", "blob", "about", "chrome", "devtools"):
        return True
    return parsed.hostname in ("localhost", "127.0.0.1", "::1", "[::1]")


@contextlib.contextmanager
def launch(
    *,
    viewport_size: tuple[int, int] = (800, 600),
    block_external_network: bool = True,
    executable_path: str | None = None,
) -> Iterator:
    """Launches headless Chromium and yields one page.

    Every launch gets a fresh temporary ``--user-data-dir`` (deleted on exit),
    so no profile state leaks between tests. Page errors and console errors are
    collected (see :func:`page_errors`, :func:`console_errors`).

    Args:
        viewport_size: (width, height) of the page in CSS pixels.
        block_external_network: abort every request that is not to localhost,
            file:// or data: URLs (Meshcat pages need nothing else; the live
            websocket goes to localhost).
        executable_path: Chromium binary; default :func:`require_browser`.

    Yields:
        A ``playwright.sync_api.Page``.
    """
    if executable_path is None:
        executable_path = require_browser()
    from playwright.sync_api import sync_playwright

    user_data_dir = tempfile.mkdtemp(prefix="msea-chromium-")
    try:
        with sync_playwright() as playwright:
            context = playwright.chromium.launch_persistent_context(
                user_data_dir,
                executable_path=executable_path,
                headless=True,
                args=list(CHROMIUM_ARGS),
                viewport={"width": viewport_size[0], "height": viewport_size[1]},
            )
            try:
                page = context.pages[0] if context.pages else context.new_page()
                _attach_error_collectors(page)
                if block_external_network:
                    page.route(
                        "**/*",
                        lambda route: (
                            route.continue_()
                            if _is_local_request(route.request.url)
                            else route.abort()
                        ),
                    )
                yield page
            finally:
                context.close()
    finally:
        shutil.rmtree(user_data_dir, ignore_errors=True)


def _attach_error_collectors(page) -> None:
    errors: list[str] = []
    console: list[str] = []
    _PAGE_ERRORS[page] = errors
    _CONSOLE_ERRORS[page] = console
    page.on("pageerror", lambda error: errors.append(str(error)))
    page.on(
        "console",
        lambda message: console.append(message.text) if message.type == "error" else None,
    )


def page_errors(page) -> list[str]:
    """Returns the uncaught page errors seen so far (a copy)."""
    return list(_PAGE_ERRORS.get(page, ()))


def console_errors(page) -> list[str]:
    """Returns the ``console.error`` messages seen so far (a copy)."""
    return list(_CONSOLE_ERRORS.get(page, ()))


def clear_errors(page) -> None:
    """Forgets the collected page and console errors of ``page``."""
    for store in (_PAGE_ERRORS, _CONSOLE_ERRORS):
        if page in store:
            store[page].clear()


def _raise_on_fatal_errors(page) -> None:
    for message in page_errors(page) + console_errors(page):
        if any(marker in message for marker in FATAL_PAGE_ERROR_MARKERS):
            raise PageError(f"the Meshcat page cannot render: {message}")


# ---------------------------------------------------------------------------
# Opening pages and waiting for scene state.
# ---------------------------------------------------------------------------


def to_url(url_or_path: str | os.PathLike) -> str:
    """Returns an http(s)/file URL for a URL string or a filesystem path."""
    text = os.fspath(url_or_path)
    if urlparse(text).scheme in ("http", "https", "file"):
        return text
    return pathlib.Path(text).resolve().as_uri()


def open_meshcat(page, url_or_path: str | os.PathLike, timeout_s: float = _DEFAULT_TIMEOUT_S):
    """Loads a Meshcat page and waits until its ``viewer`` global exists.

    Geometry arrives later (over the websocket, or from the ``StaticHtml``
    embedded commands): follow with :func:`wait_for_paths`.

    Args:
        page: a playwright Page (from :func:`launch`).
        url_or_path: ``Meshcat.web_url()`` of a live Meshcat, or the path (or
            file:// URL) of a ``StaticHtml()`` file.
        timeout_s: seconds to wait for the load and for ``viewer``.

    Returns:
        ``page``, for chaining.

    Raises:
        PageError: if the page reports that it cannot render (no WebGL).
    """
    clear_errors(page)
    page.goto(to_url(url_or_path), wait_until="load", timeout=timeout_s * 1000.0)
    deadline = time.monotonic() + timeout_s
    while not page.evaluate(
        "() => typeof viewer !== 'undefined' && viewer.scene_tree !== undefined"
    ):
        _raise_on_fatal_errors(page)
        if time.monotonic() > deadline:
            raise TimeoutError(f"no Meshcat viewer on {url_or_path} after {timeout_s} s")
        time.sleep(_POLL_INTERVAL_S)
    _raise_on_fatal_errors(page)
    return page


_SCENE_PATHS_JS = """
() => {
  const out = [];
  const walk = (node, prefix) => {
    for (const [name, child] of Object.entries(node.children)) {
      const path = prefix + "/" + name;
      out.push(path);
      walk(child, path);
    }
  };
  walk(viewer.scene_tree, "");
  return out;
}
"""


def scene_paths(page) -> list[str]:
    """Returns every path in the page's Meshcat scene tree.

    Nodes are read from ``viewer.scene_tree.children`` recursively, so the
    query never creates nodes. Geometry leaves appear as ``.../<object>``.
    """
    return page.evaluate(_SCENE_PATHS_JS)


def missing_paths(page, paths: Iterable[str]) -> list[str]:
    """Returns the members of ``paths`` that are not in the scene tree."""
    present = set(scene_paths(page))
    return [path for path in paths if _normalize(path) not in present]


def _normalize(path: str) -> str:
    return "/" + path.strip("/")


def wait_for_frames(page, count: int = 2) -> None:
    """Waits for ``count`` animation frames (lets a pending render happen)."""
    page.evaluate(
        """async (count) => {
          for (let i = 0; i < count; ++i) {
            await new Promise((resolve) => requestAnimationFrame(() => resolve()));
          }
        }""",
        count,
    )


def wait_for_paths(page, paths: Iterable[str], timeout_s: float = _DEFAULT_TIMEOUT_S) -> list[str]:
    """Waits until every path is in the scene tree and the viewer has rendered.

    Args:
        page: a page prepared by :func:`open_meshcat`.
        paths: Meshcat paths that must exist (e.g. ``"/msea/robot_bubble"``).
        timeout_s: seconds before giving up.

    Returns:
        All scene paths present once the wait succeeded.

    Raises:
        MissingScenePathsError: (an AssertionError) listing the missing paths
            when they did not all appear within ``timeout_s``.
        PageError: as soon as the page reports it cannot render.
    """
    wanted = [_normalize(path) for path in paths]
    deadline = time.monotonic() + timeout_s
    while True:
        _raise_on_fatal_errors(page)
        present = scene_paths(page)
        missing = [path for path in wanted if path not in set(present)]
        if not missing and page.evaluate("() => viewer.needs_render === false"):
            wait_for_frames(page, 2)
            return scene_paths(page)
        if time.monotonic() > deadline:
            raise MissingScenePathsError(missing, present, timeout_s)
        time.sleep(_POLL_INTERVAL_S)


# ---------------------------------------------------------------------------
# Object state and the replay animation.
# ---------------------------------------------------------------------------

_OBJECT_STATE_JS = """
(parts) => {
  let node = viewer.scene_tree;
  let effective = node.object.visible;
  for (const name of parts) {
    node = node.children[name];
    if (node === undefined) return null;
    effective = effective && node.object.visible;
  }
  const materials = [];
  const push = (object, path, shown) => {
    const list = object.material === undefined ? [] :
        (Array.isArray(object.material) ? object.material : [object.material]);
    for (const material of list) {
      if (material.color === undefined) continue;
      const hex = material.color.getHex();
      materials.push({
        path: path,
        rgb: [(hex >> 16) & 255, (hex >> 8) & 255, hex & 255],
        opacity: material.opacity,
        effective_visible: shown,
      });
    }
  };
  // Plain three.js descendants (e.g. parts of a loaded mesh) have no scene
  // tree node of their own; they are reported under their leaf's path.
  const visit_three = (object, path, visible) => {
    const shown = visible && object.visible;
    push(object, path, shown);
    for (const child of object.children) visit_three(child, path, shown);
  };
  const visit = (scene_node, path, visible) => {
    const shown = visible && scene_node.object.visible;
    const names = Object.keys(scene_node.children);
    if (names.length === 0) {
      visit_three(scene_node.object, path, visible);
      return;
    }
    push(scene_node.object, path, shown);
    for (const name of names) {
      visit(scene_node.children[name], path + "/" + name, shown);
    }
  };
  // ``effective`` includes the node's own flag, which visit() applies again
  // (harmless: a conjunction).
  visit(node, "", effective);
  const p = node.object.position, s = node.object.scale;
  return {
    visible: node.object.visible,
    effective_visible: effective,
    position_three: [p.x, p.y, p.z],
    scale: [s.x, s.y, s.z],
    materials: materials,
  };
}
"""


def object_color_and_visibility(page, path: str) -> dict | None:
    """Returns the display state of the object at a Meshcat path.

    Args:
        page: a page prepared by :func:`open_meshcat`.
        path: Meshcat path, e.g. ``"/msea/robot_bubble"``.

    Returns:
        None when the path is absent, else a dict with
        ``visible`` (the node's own flag), ``effective_visible`` (the node and
        all its ancestors visible), ``position_three`` and ``scale`` (the
        node's local three.js position, which is Drake (x, z, -y) only for a
        parent without rotation, and scale), and ``materials``: one entry per
        coloured material in the subtree with ``path`` (relative to ``path``;
        geometry leaves end in ``<object>``), ``rgb`` (0-255 sRGB, as given to
        Drake's ``Rgba``), ``opacity`` (0-1) and ``effective_visible``.
    """
    parts = [part for part in path.split("/") if part]
    return page.evaluate(_OBJECT_STATE_JS, parts)


def visible_colors(page, path: str) -> list[tuple[int, int, int]]:
    """Returns the 0-255 RGB colours of the effectively visible materials under ``path``.

    Raises:
        MissingScenePathsError: when ``path`` is not in the scene tree.
    """
    state = object_color_and_visibility(page, path)
    if state is None:
        raise MissingScenePathsError([path], scene_paths(page), 0.0)
    return [
        tuple(material["rgb"]) for material in state["materials"] if material["effective_visible"]
    ]


def replay_duration_s(page) -> float:
    """Returns the duration in seconds of the loaded animation (0 if none)."""
    return float(page.evaluate("() => viewer.animator.duration"))


def seek_replay(page, time_s: float) -> None:
    """Pauses the Meshcat animation at ``time_s`` seconds and renders that frame.

    Meshcat's animator (``viewer.animator``, a three.js AnimationMixer with one
    clip per path, keyframe times = recording frame / fps) auto-plays a
    published recording; this pauses it, calls ``viewer.animator.seek(time_s)``
    (clip time in seconds, clamped to each clip's duration) and waits until the
    frame is rendered.

    Args:
        page: a page whose recording is loaded (live page after
            ``PublishRecording()``, or a ``StaticHtml()`` file).
        time_s: replay time in seconds (the simulation time of the recording).

    Raises:
        RuntimeError: if the page has no animation loaded.
    """
    has_actions = page.evaluate(
        """(t) => {
          const animator = viewer.animator;
          if (animator.actions.length === 0) return false;
          animator.pause();
          animator.seek(t);
          animator.display_progress(t);
          return true;
        }""",
        float(time_s),
    )
    if not has_actions:
        raise RuntimeError("the Meshcat page has no recording/animation to seek")
    wait_for_frames(page, 2)


def wait_for_animation(page, timeout_s: float = _DEFAULT_TIMEOUT_S) -> float:
    """Waits until a recording is loaded into the animator; returns its duration (s)."""
    deadline = time.monotonic() + timeout_s
    while True:
        _raise_on_fatal_errors(page)
        if page.evaluate("() => viewer.animator.actions.length > 0"):
            return replay_duration_s(page)
        if time.monotonic() > deadline:
            raise TimeoutError(f"no Meshcat animation loaded after {timeout_s} s")
        time.sleep(_POLL_INTERVAL_S)


# ---------------------------------------------------------------------------
# Screenshots and pixel checks.
# ---------------------------------------------------------------------------


def set_controls_visible(page, visible: bool) -> None:
    """Shows or hides Meshcat's dat.gui control panel (it would cover pixels)."""
    page.evaluate(
        "(visible) => { viewer.gui.domElement.style.display = visible ? '' : 'none'; }",
        bool(visible),
    )


def screenshot(page, path: str | os.PathLike | None = None, *, hide_controls: bool = True) -> bytes:
    """Renders the current frame and returns it as PNG bytes.

    Args:
        page: a Meshcat page.
        path: where to also write the PNG, or None.
        hide_controls: hide the dat.gui panel so only the 3D view is captured.

    Returns:
        The PNG file contents.
    """
    if hide_controls:
        set_controls_visible(page, False)
    page.evaluate("() => viewer.set_dirty()")
    wait_for_frames(page, 2)
    png = page.screenshot(path=None if path is None else os.fspath(path))
    if hide_controls:
        set_controls_visible(page, True)
    return png


def image_rgb(png: bytes | str | os.PathLike) -> np.ndarray:
    """Decodes a PNG (bytes or path) into an (H, W, 3) uint8 array."""
    from PIL import Image

    source = io.BytesIO(png) if isinstance(png, (bytes, bytearray)) else os.fspath(png)
    with Image.open(source) as image:
        return np.asarray(image.convert("RGB"))


def count_pixels_near(
    png: bytes | str | os.PathLike | np.ndarray,
    rgb: Sequence[float],
    tolerance: float = 30.0,
) -> int:
    """Counts the pixels within ``tolerance`` of a colour.

    Args:
        png: PNG bytes, a PNG path, or an (H, W, 3) uint8 array.
        rgb: target colour, 0-255 per channel.
        tolerance: maximum Euclidean RGB distance (0-255 units) from ``rgb``.

    Returns:
        Number of pixels whose colour lies within ``tolerance`` of ``rgb``.
    """
    pixels = png if isinstance(png, np.ndarray) else image_rgb(png)
    distance = np.linalg.norm(pixels.astype(np.float64) - np.asarray(rgb, float), axis=-1)
    return int(np.count_nonzero(distance <= tolerance))


def count_pixels_dominated_by(
    png: bytes | str | os.PathLike | np.ndarray,
    channel: str,
    margin: float = 40.0,
) -> int:
    """Counts the pixels whose ``channel`` exceeds both other channels by ``margin``.

    A hue test that does not depend on lighting or on the translucent blend
    with the background (Meshcat's default background is a grey-blue
    gradient whose channels differ by less than ~20 out of 255).

    Args:
        png: PNG bytes, a PNG path, or an (H, W, 3) uint8 array.
        channel: ``"r"``, ``"g"`` or ``"b"``.
        margin: required lead over each other channel, 0-255 units.

    Returns:
        Number of such pixels.
    """
    index = "rgb".index(channel)
    pixels = (png if isinstance(png, np.ndarray) else image_rgb(png)).astype(np.int32)
    others = [pixels[..., i] for i in range(3) if i != index]
    lead = pixels[..., index] - np.maximum(others[0], others[1])
    return int(np.count_nonzero(lead >= margin))


# ---------------------------------------------------------------------------
# Framing: where objects land on the screen.
# ---------------------------------------------------------------------------

_NODE_JS = """
  let node = viewer.scene_tree;
  for (const name of parts) {
    node = node.children[name];
    if (node === undefined) return null;
  }
"""

_SET_VISIBLE_JS = (
    "([parts, visible]) => {"
    + _NODE_JS
    + """
  node.object.visible = visible;
  viewer.set_dirty();
  return true;
}"""
)

_SCREEN_BOX_JS = (
    "(parts) => {"
    + _NODE_JS
    + """
  const Vector = node.object.position.constructor;
  viewer.scene.updateMatrixWorld(true);
  viewer.camera.updateMatrixWorld(true);
  let box = null;
  node.object.traverseVisible((object) => {
    if (object.geometry === undefined) return;
    const geometry = object.geometry;
    if (geometry.boundingBox === null) geometry.computeBoundingBox();
    const b = geometry.boundingBox;
    for (const x of [b.min.x, b.max.x]) for (const y of [b.min.y, b.max.y])
      for (const z of [b.min.z, b.max.z]) {
        const p = new Vector(x, y, z).applyMatrix4(object.matrixWorld).project(viewer.camera);
        // NDC -> fractions of the canvas, y down as in a screenshot.
        const u = 0.5 * (p.x + 1.0), v = 0.5 * (1.0 - p.y);
        if (box === null) box = [u, v, u, v];
        box = [Math.min(box[0], u), Math.min(box[1], v), Math.max(box[2], u), Math.max(box[3], v)];
      }
  });
  return box;
}"""
)


def set_visible(page, path: str, visible: bool) -> None:
    """Shows or hides the scene node at ``path`` in the page (not in the server).

    Raises:
        MissingScenePathsError: when ``path`` is not in the scene tree.
    """
    parts = [part for part in path.split("/") if part]
    if not page.evaluate(_SET_VISIBLE_JS, [parts, bool(visible)]):
        raise MissingScenePathsError([path], scene_paths(page), 0.0)
    wait_for_frames(page, 2)


def screen_box(page, path: str) -> tuple[float, float, float, float] | None:
    """The screen rectangle covered by the visible geometry under ``path``.

    The corners of every visible geometry's bounding box are projected with
    the page's camera.

    Returns:
        (left, top, right, bottom) as fractions of the canvas width and
        height (0 = left/top edge, 1 = right/bottom edge; values outside
        [0, 1] are off screen), or None when nothing under ``path`` is visible.

    Raises:
        MissingScenePathsError: when ``path`` is not in the scene tree.
    """
    parts = [part for part in path.split("/") if part]
    if page.evaluate("(parts) => {" + _NODE_JS + " return true; }", parts) is None:
        raise MissingScenePathsError([path], scene_paths(page), 0.0)
    box = page.evaluate(_SCREEN_BOX_JS, parts)
    return None if box is None else tuple(box)


_SLIDER_INPUT_JS = """
(label) => {
  for (const name of document.querySelectorAll('.dg .property-name')) {
    if (name.textContent !== label) continue;
    const input = name.parentElement.querySelector('input');
    if (input) return input;
  }
  return null;
}
"""


def type_slider_value(page, label: str, text: str) -> None:
    """Types ``text`` into a Meshcat slider's number box and presses Enter, like a user.

    Raises:
        AssertionError: if the page has no slider with this label.
    """
    handle = page.evaluate_handle(_SLIDER_INPUT_JS, label).as_element()
    assert handle is not None, f"no slider {label!r} in the control panel"
    handle.fill(text)
    handle.press("Enter")
    wait_for_frames(page, 2)


def slider_text(page, label: str) -> str:
    """The value a Meshcat slider's number box shows in the page."""
    return page.evaluate(
        "(label) => { const input = (" + _SLIDER_INPUT_JS + ")(label);"
        " return input === null ? null : input.value; }",
        label,
    )


def control_label_layout(page) -> dict[str, tuple[float, float, float]]:
    """(text width, text height, box width) in CSS pixels of every control-panel label.

    A label wider than its box wraps, and the panel's fixed row height then
    cuts its second line off: a text height of more than one line (about 12
    px) means the label is cut.
    """
    rows = page.evaluate(
        """() => Array.from(document.querySelectorAll('.dg .property-name')).map((e) => {
          const range = document.createRange();
          range.selectNodeContents(e);
          const r = range.getBoundingClientRect();
          return [e.textContent, r.width, r.height, e.clientWidth];
        })"""
    )
    return {text: (width, height, box) for text, width, height, box in rows}


def legend_pixels(png: bytes, box) -> tuple[int, int]:
    """(light neutral card pixels, dark text pixels) inside a screen box.

    A legend card is light and neutral (R = G = B ~ 220 measured), Meshcat's
    background gradient bluish (B leads R by ~11); the text is near black.

    Args:
        png: a screenshot.
        box: (left, top, right, bottom) as fractions of the screenshot.
    """
    pixels = image_rgb(png).astype(int)
    height, width = pixels.shape[:2]
    left, top, right, bottom = box
    region = pixels[
        max(int(top * height), 0) : min(int(bottom * height), height),
        max(int(left * width), 0) : min(int(right * width), width),
    ]
    neutral = np.abs(region[..., 2] - region[..., 0]) <= 4
    light = np.all(region >= 205, axis=-1) & neutral
    dark = np.all(region <= 60, axis=-1)
    return int(np.count_nonzero(light)), int(np.count_nonzero(dark))
