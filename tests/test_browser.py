"""The demo's replay in a real browser: headless Chromium renders the 3-D scene.

``drake-snake demo`` writes Meshcat's standalone HTML; Chromium opens it as a file,
runs its WebGL (software rendering, no GPU), and takes a screenshot. The scene has
rendered when the arm's own colours, read from its SDF, cover a visible patch of the
picture; a blank page, a page whose script failed, or a camera pointed away does not.

Chromium is Debian's ``chromium`` package (.ci/run installs it). Without it the test
is skipped, unless the environment variable CI is set: there it fails, so that CI
cannot pass by skipping.

Run as a script to make the README's picture from a full-length demo:
``python tests/test_browser.py docs/images/demo.png``.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

#: Seconds of demo simulated for the test (the replay needs a few frames, not the run).
TEST_DURATION = 1.0
WINDOW = (1280, 800)
#: Virtual milliseconds Chromium lets the page run (load, parse the scene, animate)
#: before the screenshot; virtual time advances as fast as the page allows.
VIRTUAL_TIME_BUDGET_MS = 15000
#: Wall-clock seconds one Chromium run may take (a run takes 4-10 s on a loaded 2-core
#: machine); past it the run's whole process group (browser, zygotes, renderers, GPU
#: process) is killed.
CHROMIUM_TIMEOUT_S = 60
#: Runs per screenshot. About one headless run in ten never ends: the scene renders
#: (the GPU process logs its ReadPixels) but the virtual time budget never expires, so
#: no screenshot is written and the browser idles. A fresh run with a fresh profile
#: does not repeat it as a rule; on a machine busy with other work three stalls in a
#: row were seen once. The stall is Chromium's, hence the retries.
CHROMIUM_ATTEMPTS = 5
#: A colour class is present when at least this many pixels fall in it.
MIN_PIXELS = 300
#: Hue window (fraction of the colour wheel) and the fraction of the reference
#: saturation a pixel needs: shading changes brightness, far less hue or saturation.
HUE_TOLERANCE = 0.04
SATURATION_FRACTION = 0.6


def chromium_path():
    """Debian's chromium, or None."""
    for name in ("chromium", "chromium-browser"):
        path = shutil.which(name)
        if path:
            return path
    return "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None


def require_chromium():
    """The chromium executable; skips the test without one, fails it when CI is set."""
    path = chromium_path()
    if path is None:
        message = "chromium is not installed (apt-get install -y chromium; .ci/run does it)"
        if os.environ.get("CI", "").lower() not in ("", "0", "false", "no"):
            pytest.fail(f"CI is set and {message}")
        pytest.skip(message)
    return path


@pytest.fixture(scope="module")
def chromium():
    return require_chromium()


def arm_colours():
    """The arm's visual colours (RGB in [0, 1]), read from the committed SDF."""
    from drake_snake.model import paper_sdf_path

    text = paper_sdf_path().read_text(encoding="utf-8")
    found = re.findall(r"<visual\b.*?<diffuse>([^<]+)</diffuse>", text, flags=re.S)
    colours = {tuple(float(x) for x in c.split()[:3]) for c in found}
    if not colours:
        raise ValueError("no <diffuse> colour in the arm's SDF visuals")
    return sorted(colours)


def colour_pixel_counts(image, colours):
    """For each reference RGB colour, how many pixels of ``image`` (H, W, 3|4 in [0, 1])
    have its hue (within HUE_TOLERANCE) and most of its saturation."""
    from matplotlib.colors import rgb_to_hsv

    rgb = np.asarray(image, dtype=float)[..., :3]
    hsv = rgb_to_hsv(np.clip(rgb, 0.0, 1.0))
    counts = []
    for colour in colours:
        h, s, v = rgb_to_hsv(np.asarray(colour, dtype=float))
        dh = np.abs(hsv[..., 0] - h)
        dh = np.minimum(dh, 1.0 - dh)  # hue is an angle
        mask = (dh < HUE_TOLERANCE) & (hsv[..., 1] >= SATURATION_FRACTION * s)
        # not black: a shadowed pixel's hue is noise
        mask &= hsv[..., 2] >= 0.25 * v
        counts.append(int(mask.sum()))
    return counts


def run_bounded(cmd, timeout):
    """Run cmd in its own session with its output in a file; (exit code or None on
    timeout, output). On timeout the whole session is killed.

    Not subprocess.run(capture_output=True, timeout=...): that kills only the direct
    child and then waits for the pipes to close, which Chromium's helper processes
    (they inherit the pipes) never do: the wait, and the test, hang past the timeout."""
    with tempfile.TemporaryFile() as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            code = None
        finally:
            # the helpers can outlive the browser process: end the whole group either way
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()
        log.seek(0)
        return code, log.read().decode("utf-8", errors="replace")


def screenshot(chromium_exe, html, png, budget_ms=VIRTUAL_TIME_BUDGET_MS):
    """Open ``html`` as a file in headless Chromium and write a PNG screenshot (at most
    CHROMIUM_ATTEMPTS runs of at most CHROMIUM_TIMEOUT_S seconds each)."""
    html, png = Path(html).resolve(), Path(png).resolve()
    png.parent.mkdir(parents=True, exist_ok=True)
    failures = []
    for attempt in range(CHROMIUM_ATTEMPTS):
        png.unlink(missing_ok=True)
        code, output = _chromium_once(chromium_exe, html, png, budget_ms)
        if code == 0 and png.is_file():
            return png
        what = "timed out" if code is None else f"exit {code}"
        failures.append(f"run {attempt + 1}: {what}\n{output[-2000:]}")
    raise RuntimeError("chromium failed:\n" + "\n".join(failures))


def _chromium_once(chromium_exe, html, png, budget_ms):
    with tempfile.TemporaryDirectory(prefix="drake-snake-chromium-") as profile:
        cmd = [
            chromium_exe,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            # WebGL on the CPU (SwiftShader); newer Chromium wants it asked for
            "--enable-unsafe-swiftshader",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--no-first-run",
            "--no-default-browser-check",
            "--hide-scrollbars",
            "--force-device-scale-factor=1",
            f"--user-data-dir={profile}",
            f"--window-size={WINDOW[0]},{WINDOW[1]}",
            f"--virtual-time-budget={budget_ms}",
            f"--screenshot={png}",
            html.as_uri(),
        ]
        return run_bounded(cmd, CHROMIUM_TIMEOUT_S)


def write_demo_html(html, duration, cwd):
    """``drake-snake demo --duration D --html HTML``, as a user runs it."""
    proc = subprocess.run(
        [sys.executable, "-m", "drake_snake.cli", "demo", "--html", str(html)]
        + ([] if duration is None else ["--duration", str(duration)]),
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=1800,
    )
    if proc.returncode != 0:
        raise RuntimeError(f"drake-snake demo failed:\n{proc.stderr[-4000:]}")
    return Path(html)


@pytest.fixture(scope="module")
def demo_screenshot(chromium, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("browser")
    html = write_demo_html(tmp / "demo.html", TEST_DURATION, tmp)
    png = screenshot(chromium, html, tmp / "demo.png")
    keep = os.environ.get("DRAKE_SNAKE_KEEP_SCREENSHOT")
    if keep:  # e.g. to look at what the test saw
        shutil.copyfile(png, keep)
    return png


def test_a_missing_browser_skips_only_outside_ci(monkeypatch):
    monkeypatch.setattr(sys.modules[__name__], "chromium_path", lambda: None)
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="CI is set"):
        require_chromium()
    monkeypatch.delenv("CI")
    with pytest.raises(pytest.skip.Exception):
        require_chromium()


def test_a_run_past_its_timeout_ends_with_all_its_processes():
    """The cause of the old hang, reproduced without a browser: a child that leaves a
    helper process holding its output. run_bounded returns at the timeout and the
    helper is gone (subprocess.run(capture_output=True) would wait for the helper)."""
    import time

    script = "sleep 60 & echo $! ; wait"
    t0 = time.monotonic()
    code, output = run_bounded(["bash", "-c", script], timeout=1.0)
    assert code is None
    assert time.monotonic() - t0 < 20.0
    helper = int(output.split()[0])
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline:
        try:
            os.kill(helper, 0)
        except ProcessLookupError:
            break
        time.sleep(0.05)
    else:
        raise AssertionError(f"helper process {helper} outlived the timeout")
    # a run that ends in time gives its exit code and its output
    assert run_bounded(["bash", "-c", "echo hi; exit 3"], timeout=30.0) == (3, "hi\n")


def test_a_stalled_chromium_run_is_retried(tmp_path, monkeypatch):
    """A stand-in browser that stalls on its first run (a helper holding on) and writes
    the screenshot on its second: screenshot() ends the first at the timeout, retries."""
    marker = tmp_path / "ran-once"
    fake = tmp_path / "fake-chromium"
    fake.write_text(
        "#!/bin/bash\n"
        'for a in "$@"; do case "$a" in --screenshot=*) png="${a#--screenshot=}";; esac; done\n'
        f'if [ ! -e "{marker}" ]; then touch "{marker}"; sleep 60 & wait; fi\n'
        'printf png > "$png"\n'
    )
    fake.chmod(0o755)
    monkeypatch.setattr(sys.modules[__name__], "CHROMIUM_TIMEOUT_S", 1.0)
    png = screenshot(str(fake), tmp_path / "page.html", tmp_path / "shot.png")
    assert marker.exists() and png.read_bytes() == b"png"
    # a browser that always stalls fails after CHROMIUM_ATTEMPTS bounded runs
    marker.unlink()
    fake.write_text("#!/bin/bash\nsleep 60 & wait\n")
    with pytest.raises(RuntimeError, match="timed out"):
        screenshot(str(fake), tmp_path / "page.html", tmp_path / "shot.png")


def test_colour_counter_tells_the_arm_from_the_background():
    """The check itself: a grey gradient has no arm pixels; shaded arm colours count."""
    colours = arm_colours()
    assert len(colours) == 2  # the SDF alternates two link colours
    h, w = 200, 300
    grey = np.linspace(0.35, 0.9, h)[:, None, None] * np.ones((h, w, 3))
    assert colour_pixel_counts(grey, colours) == [0, 0]
    # the translucent light-blue pipe over grey is not the arm's dark blue
    pipe = 0.75 * grey + 0.25 * np.array([0.55, 0.7, 0.85])
    assert colour_pixel_counts(pipe, colours) == [0, 0]
    img = grey.copy()
    for i, c in enumerate(colours):
        for j, shade in enumerate((0.6, 1.0, 1.1)):  # shadowed and lit sides of a capsule
            rows = slice(20 + 60 * i, 40 + 60 * i)
            cols = slice(10 + 60 * j, 50 + 60 * j)
            img[rows, cols] = np.clip(shade * np.asarray(c), 0.0, 1.0)
    assert colour_pixel_counts(img, colours) == [3 * 20 * 40] * 2


def test_demo_replay_renders_the_arm_in_chromium(demo_screenshot):
    import matplotlib.image

    image = matplotlib.image.imread(demo_screenshot)
    assert image.shape[:2] == (WINDOW[1], WINDOW[0])
    rgb = image[..., :3]
    # not a blank page: the picture varies
    assert float(rgb.std()) > 0.02
    counts = colour_pixel_counts(rgb, arm_colours())
    assert min(counts) >= MIN_PIXELS, f"arm colours {arm_colours()}: pixel counts {counts}"


def main(argv):
    """Write the README picture from a full-length demo: test_browser.py OUT.png [DURATION]."""
    if len(argv) not in (1, 2):
        print(__doc__)
        return 2
    exe = chromium_path()
    if exe is None:
        print("chromium is not installed", file=sys.stderr)
        return 1
    out = Path(argv[0])
    duration = float(argv[1]) if len(argv) == 2 else None
    with tempfile.TemporaryDirectory(prefix="drake-snake-demo-") as tmp:
        html = write_demo_html(Path(tmp) / "demo.html", duration, tmp)
        screenshot(exe, html, out)
    import matplotlib.image

    counts = colour_pixel_counts(matplotlib.image.imread(out), arm_colours())
    print(f"wrote {out}; arm colour pixels {counts}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
