"""JupyterLab as a new user meets it: headless Chromium opens notebook 00 by double-click in the
file browser, runs all cells, finds the figure and no error or warning output, and turns the
live 3D view (pyvista's trame backend) with a mouse drag, served through JupyterLab's own port
(the browser cannot reach any other).

Needs Debian's ``chromium`` and ``chromium-driver`` (``.ci/run`` installs them) and the
``browser`` extra (selenium, JupyterLab; ``make test`` installs it); skipped without them.
JupyterLab runs from this venv on a copy of the notebooks, with the project's default-viewer
setting installed exactly as ``make lab`` installs it.
"""

import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from trussdesign.paths import source_root

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMEDRIVER = shutil.which("chromedriver")
pytestmark = [
    pytest.mark.notebook,
    pytest.mark.skipif(
        not (CHROMIUM and CHROMEDRIVER),
        reason="needs chromium and chromium-driver (apt; .ci/run installs them)",
    ),  # fmt: skip
]
selenium = pytest.importorskip("selenium", reason="the browser extra is not installed")
pytest.importorskip("jupyterlab", reason="the jupyter extra is not installed")

TOKEN = "trussdesign-browser-test"
#: text that must not appear in any output of a clean run
BAD_OUTPUT = ("Traceback", "Error", "IProgress not found", "bad X server connection")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait(predicate, timeout: float, what: str, poll: float = 0.25):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        value = predicate()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout:.0f} s waiting for {what}")


@pytest.fixture
def lab(tmp_path):
    """A JupyterLab server on a copy of ``notebooks/`` with the project's settings."""
    root = tmp_path / "checkout"
    shutil.copytree(source_root() / "notebooks", root / "notebooks")
    settings = Path(sys.prefix) / "share" / "jupyter" / "lab" / "settings"
    settings.mkdir(parents=True, exist_ok=True)
    shutil.copy(source_root() / "jupyter" / "overrides.json", settings / "overrides.json")
    port = _free_port()
    env = {**os.environ, "JUPYTER_RUNTIME_DIR": str(tmp_path / "runtime"),
           "JUPYTERLAB_WORKSPACES_DIR": str(tmp_path / "workspaces")}  # fmt: skip
    for batch_only in ("TRUSSDESIGN_BATCH", "MPLBACKEND", "PYVISTA_OFF_SCREEN"):
        env.pop(batch_only, None)  # an interactive session, as a person opens it
    env["TRUSSDESIGN_SCALE"] = "ci"  # as `make lab SCALE=ci` sets it
    env["TRUSSDESIGN_ROOT"] = str(root)  # data, build and figures in the copy: an empty cache
    cmd = [sys.executable, "-m", "jupyterlab", "--no-browser", f"--port={port}",
           f"--ServerApp.token={TOKEN}", f"--ServerApp.root_dir={root}",
           "--LabApp.expose_app_in_browser=True", "--ServerApp.ip=127.0.0.1",
           "--ServerApp.contents_manager_class=trussdesign.lab.ContentsManager"]  # fmt: skip
    if os.geteuid() == 0:  # CI runs as root
        cmd.append("--allow-root")
    log = open(tmp_path / "lab.log", "w")  # noqa: SIM115 (closed below)
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        url = f"http://127.0.0.1:{port}"

        def up():
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=1):
                    return True
            except OSError:
                return proc.poll() is not None and pytest.fail(
                    f"JupyterLab exited: {(tmp_path / 'lab.log').read_text()[-2000:]}"
                )

        _wait(up, 60, "JupyterLab to listen")
        yield url, root
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
        log.close()


@pytest.fixture
def browser():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    # JupyterLab is reached at 127.0.0.1 and "localhost" resolves nowhere: a live view that
    # asked the page to load its own port (http://localhost:<port>) fails, as it does where
    # only JupyterLab's port is tunnelled; one served through JupyterLab's port works
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                "--window-size=1400,1000", "--disable-gpu",
                "--host-resolver-rules=MAP localhost ~NOTFOUND"):  # fmt: skip
        opts.add_argument(arg)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
    try:
        yield driver
    finally:
        driver.quit()


def _double_click(driver, name: str):
    """Double-click the file browser's entry ``name`` once it is shown (the listing re-renders
    while it loads: retry on a stale or not yet laid out element)."""
    from selenium.common.exceptions import WebDriverException
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    xpath = f"//li[contains(@class, 'jp-DirListing-item')][.//span[text()='{name}']]"

    def click():
        try:
            shown = [e for e in driver.find_elements(By.XPATH, xpath) if e.is_displayed()]
            if shown:
                ActionChains(driver).double_click(shown[0]).perform()
                return True
        except WebDriverException:
            pass
        return False

    _wait(click, 60, f"{name} in the file browser")


def _drag_turns_the_3d_view(driver):
    """The notebook's 3D view is live (pyvista's trame backend, an iframe served by the
    kernel): it shows a rendered picture, stays still on its own, and a mouse drag on it turns
    the lattice, so what it shows changes."""
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    frames = _wait(lambda: [f for f in driver.find_elements(By.CSS_SELECTOR,
                   ".jp-OutputArea-output iframe") if f.is_displayed()], 120,
                   "the live 3D view (an iframe in the output)")  # fmt: skip
    frame = frames[0]
    src = frame.get_attribute("src") or ""
    assert "/proxy/" in src and "localhost" not in src, f"the view is not proxied: {src}"
    driver.execute_script("arguments[0].scrollIntoView({block: 'center'});", frame)

    def picture():
        driver.switch_to.frame(frame)
        try:
            shown = [e for e in driver.find_elements(By.CSS_SELECTOR, "canvas, img")
                     if e.is_displayed() and e.size["width"] > 100]  # fmt: skip
            return bool(shown)
        finally:
            driver.switch_to.default_content()

    _wait(picture, 120, "the 3D view's picture")

    def still():  # two looks a second apart agree: the view has loaded and does not move
        a = frame.screenshot_as_png
        time.sleep(1.0)
        return frame.screenshot_as_png if frame.screenshot_as_png == a else None

    before = _wait(still, 60, "the 3D view to settle")
    ActionChains(driver).move_to_element(frame).click_and_hold().move_by_offset(60, 25).pause(
        0.3
    ).move_by_offset(60, 25).release().perform()

    # the kernel renders the turned view and streams it: a clearly different picture (a
    # streaming artefact changes a few pixels, a turn of the lattice a tenth of them or more)
    _wait(lambda: _changed_fraction(before, frame.screenshot_as_png) > 0.02, 30,
          "the 3D view to turn after a drag", poll=1.0)  # fmt: skip


def _changed_fraction(png_a: bytes, png_b: bytes) -> float:
    """The fraction of pixels that differ clearly (by more than a quarter of the range in some
    channel) between two screenshots of the same size."""
    import io

    import matplotlib.image as mpimg
    import numpy as np

    a = mpimg.imread(io.BytesIO(png_a), format="png")[..., :3]
    b = mpimg.imread(io.BytesIO(png_b), format="png")[..., :3]
    if a.shape != b.shape:
        return 1.0
    return float((np.abs(a - b).max(axis=2) > 0.25).mean())


_KERNEL_STATUS = (
    "const w = window.jupyterapp.shell.currentWidget;"
    "const k = w && w.sessionContext && w.sessionContext.session"
    " && w.sessionContext.session.kernel; return k ? k.status : null;"
)


def _open_clean(browser, url, name: str):
    """Open ``notebooks/<name>`` by double-click, wait for its kernel, and check that opening
    it left it unmodified."""
    from selenium.webdriver.common.by import By

    browser.get(f"{url}/lab?token={TOKEN}")
    _double_click(browser, "notebooks")
    _double_click(browser, name)
    # the default viewer opened it as a notebook (cells), not in the text editor
    _wait(lambda: browser.find_elements(By.CSS_SELECTOR, ".jp-NotebookPanel .jp-Cell"), 60,
          f"the notebook view of {name}")  # fmt: skip
    _wait(lambda: browser.execute_script(_KERNEL_STATUS) == "idle", 120, "the kernel to start")
    dirty = "return window.jupyterapp.shell.currentWidget.context.model.dirty;"
    assert browser.execute_script(dirty) is False, f"{name} shows unsaved changes on opening"


def _run_all(browser, timeout: float, seen=None) -> str:
    """Run every cell and wait until all have run; returns the outputs' text. ``seen``: a CSS
    selector whose elements, if they show at any moment of the run, make ``_run_all.seen``
    true (a progress bar may close when its work is done)."""
    from selenium.webdriver.common.by import By

    browser.execute_script("window.jupyterapp.commands.execute('notebook:run-all-cells');")
    _run_all.seen = False

    def done():
        if seen and not _run_all.seen:
            _run_all.seen = bool(browser.find_elements(By.CSS_SELECTOR, seen))
        found = browser.find_elements(By.CSS_SELECTOR, ".jp-CodeCell .jp-InputPrompt")
        prompts = [e.text for e in found]
        return (
            prompts
            and all(p.strip() not in ("[ ]:", "[*]:", "") for p in prompts)
            and (browser.execute_script(_KERNEL_STATUS) == "idle")
        )

    _wait(done, timeout, "every cell to run", poll=0.5)
    outputs = browser.find_elements(By.CSS_SELECTOR, ".jp-OutputArea-output")
    text = "\n".join(o.text for o in outputs)
    bad = [b for b in BAD_OUTPUT if b in text]
    assert not bad, f"the run printed {bad}:\n{text[-3000:]}"
    return text


def test_notebook_00_opens_by_double_click_and_runs_clean(lab, browser):
    from selenium.webdriver.common.by import By

    url, root = lab
    before = (root / "notebooks" / "00_quickstart.py").read_text()
    _open_clean(browser, url, "00_quickstart.py")
    text = _run_all(browser, 300)
    assert "scale='ci'" in text, "the session's scale ($TRUSSDESIGN_SCALE) was not used"
    errors = browser.find_elements(By.CSS_SELECTOR, ".jp-OutputArea-output[data-mime-type="
                                   "'application/vnd.jupyter.stderr']")  # fmt: skip
    assert not [e.text for e in errors if e.text.strip()], "stderr output in a clean run"
    assert browser.find_elements(By.CSS_SELECTOR, ".jp-OutputArea-output img"), "no figure"
    _drag_turns_the_3d_view(browser)
    # opening and running does not change the file (its header is what JupyterLab writes)
    browser.execute_script("window.jupyterapp.commands.execute('docmanager:save');")
    time.sleep(2)
    assert (root / "notebooks" / "00_quickstart.py").read_text() == before


def test_notebook_06_at_ci_shows_progress_and_says_what_it_found(lab, browser):
    """Notebook 06 from an empty cache at the session's scale (``ci``): it builds the dataset
    and trains the model with progress bars, and every output is a sentence, never a bare
    "None" (the ``ci`` model often finds no valid design, and says so)."""
    import re

    url, root = lab
    before = (root / "notebooks" / "06_inverse_design.py").read_text()
    _open_clean(browser, url, "06_inverse_design.py")
    text = _run_all(browser, 600, seen=".jp-OutputArea-output .widget-hprogress")
    assert _run_all.seen, "no progress bar while the dataset was built and the model trained"
    nones = [line for line in text.splitlines() if re.search(r"\bNone\b", line)]
    assert not nones, f"outputs print None: {nones[:5]}"
    assert (root / "notebooks" / "06_inverse_design.py").read_text() == before
