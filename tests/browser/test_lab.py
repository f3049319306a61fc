"""JupyterLab in a real browser: `make test-lab` (run by .ci/run after `make test`).

Starts JupyterLab from the project's venv on a free local port with a random token, opens a copy
of ``00_quickstart`` carrying its smoke parameters through the UI (the file browser), runs all
cells from the Run menu, and checks what a person would see: no cell shows an error, the learning
curve image renders, and the kernel is the project's (``make kernel``: "Python (fml .venv)").
Screenshots go to ``results/lab-test/`` (``FML_LAB_TEST_OUT`` elsewhere); the server is shut
down whatever happens. Needs Chromium (``make browser`` installs Debian's when missing); the
browser is driven by Playwright, pointed at that executable.
"""

from __future__ import annotations

import json
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

import nbformat
import pytest

from fml.experiment.notebooks import parameterized_copy
from fml.paths import RESULTS_DIR

pytestmark = pytest.mark.lab

NOTEBOOK = "00_quickstart"
KERNEL_NAME = "fml"
KERNEL_DISPLAY = "Python (fml .venv)"
RUN_TIMEOUT_S = 240  # the smoke quickstart runs in well under a minute; generous for a slow CI
OUT = Path(os.environ.get("FML_LAB_TEST_OUT", RESULTS_DIR / "lab-test"))


def chromium_executable() -> str:
    """Debian's Chromium: the real binary behind the /usr/bin/chromium wrapper script."""
    for candidate in ("/usr/lib/chromium/chromium", shutil.which("chromium") or "",
                      shutil.which("chromium-browser") or ""):  # fmt: skip
        if candidate and os.access(candidate, os.X_OK):
            return candidate
    pytest.fail("no Chromium found: run `make browser` (apt-get install chromium)")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def get_json(url: str) -> object:
    with urllib.request.urlopen(url, timeout=10) as r:
        return json.loads(r.read())


class Lab:
    """A JupyterLab server on ``root`` (a throw-away folder), reachable at ``url`` with ``token``."""

    def __init__(self, root: Path, settings: Path) -> None:
        self.root = root
        self.port = free_port()
        self.token = secrets.token_hex(24)
        self.url = f"http://127.0.0.1:{self.port}"
        env = dict(os.environ, JUPYTERLAB_SETTINGS_DIR=str(settings),
                   JUPYTERLAB_WORKSPACES_DIR=str(settings / "workspaces"))  # fmt: skip
        # as a person's `make lab`: the kernel's inline figures (the tests' Agg would hide them)
        env.pop("MPLBACKEND", None)
        cmd = [
            str(Path(sys.executable).with_name("jupyter")), "lab", "--no-browser",
            f"--ServerApp.port={self.port}", "--ServerApp.port_retries=0",
            "--ServerApp.ip=127.0.0.1", f"--IdentityProvider.token={self.token}",
            f"--ServerApp.root_dir={root}", "--ServerApp.allow_root=True",
            "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
        ]  # fmt: skip
        self.log = open(root.parent / "jupyterlab.log", "w")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(
            cmd, stdout=self.log, stderr=subprocess.STDOUT, env=env, start_new_session=True
        )

    def api(self, path: str) -> object:
        return get_json(f"{self.url}/api/{path}?token={self.token}")

    def wait_ready(self, timeout_s: float = 60) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout_s:
            if self.proc.poll() is not None:
                raise RuntimeError(f"JupyterLab exited with {self.proc.returncode}")
            try:
                self.api("status")
                return
            except OSError:
                time.sleep(0.5)
        raise TimeoutError(f"JupyterLab did not answer within {timeout_s}s")

    def stop(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGTERM)
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        self.log.close()


@pytest.fixture
def lab(tmp_path: Path) -> Iterator[Lab]:
    root, settings = tmp_path / "notebooks", tmp_path / "settings"
    parameterized_copy(NOTEBOOK, "smoke", root)
    # every cell rendered (no virtual scrolling), no news pop-up over the screenshots
    for plugin, values in {
        "notebook-extension/tracker": {"windowingMode": "none"},
        "apputils-extension/notification": {"fetchNews": "false", "checkForUpdates": False},
    }.items():
        f = settings / "@jupyterlab" / f"{plugin}.jupyterlab-settings"
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(json.dumps(values))
    server = Lab(root, settings)
    try:
        server.wait_ready()
        yield server
    finally:
        server.stop()
        assert server.proc.poll() is not None, "the JupyterLab server is still running"


def test_quickstart_runs_in_jupyterlab(lab: Lab) -> None:
    from playwright.sync_api import expect, sync_playwright

    OUT.mkdir(parents=True, exist_ok=True)
    # the project's kernel is registered and is this venv's python
    specs = lab.api("kernelspecs")["kernelspecs"]  # type: ignore[index]
    assert KERNEL_NAME in specs, f"kernel {KERNEL_NAME!r} not registered: run `make kernel`"
    argv0 = Path(specs[KERNEL_NAME]["spec"]["argv"][0])
    venv_bin = Path(sys.executable).parent  # make test-lab runs this test from the project's .venv
    assert argv0.parent.resolve() == venv_bin.resolve(), (
        f"kernel {KERNEL_NAME!r} runs {argv0}, not the project's venv ({venv_bin})"
    )

    with sync_playwright() as p:
        browser = p.chromium.launch(
            executable_path=chromium_executable(), headless=True,
            args=["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
        )  # fmt: skip
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        try:
            # open the notebook through the UI: the file browser, double-click
            page.goto(f"{lab.url}/lab?token={lab.token}")
            entry = page.locator(".jp-DirListing-item", has_text=f"{NOTEBOOK}.ipynb")
            expect(entry).to_be_visible(timeout=60_000)
            entry.dblclick()
            panel = page.locator(".jp-NotebookPanel:visible")
            expect(panel).to_be_visible(timeout=30_000)
            kernel = panel.locator(".jp-KernelName")
            expect(kernel).to_have_text(KERNEL_DISPLAY, timeout=60_000)
            indicator = panel.locator(".jp-Notebook-ExecutionIndicator")
            expect(indicator).to_have_attribute("data-status", "idle", timeout=60_000)
            page.screenshot(path=str(OUT / "01-opened.png"))

            # Run > Run All Cells
            page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
            page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()
            cells = panel.locator(".jp-CodeCell")
            n_code = cells.count()
            assert n_code >= 5
            prompts = panel.locator(".jp-CodeCell .jp-InputPrompt")
            t0 = time.monotonic()
            while True:
                texts = prompts.all_inner_texts()
                done = [t for t in texts if t.strip() not in ("[ ]:", "[*]:", "")]
                if len(done) == n_code and indicator.get_attribute("data-status") == "idle":
                    break
                assert time.monotonic() - t0 < RUN_TIMEOUT_S, (
                    f"cells still running after {RUN_TIMEOUT_S}s: {texts}"
                )
                time.sleep(1)

            # no cell shows an error (JupyterLab marks error outputs with the error mime type)
            errors = panel.locator(
                '.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.error"]'
            )
            tracebacks = panel.locator(".jp-OutputArea-output", has_text="Traceback")
            assert errors.count() == 0 and tracebacks.count() == 0, tracebacks.all_inner_texts()

            # the learning curve renders: an image with real pixels, after the heading
            image = panel.locator(".jp-RenderedImage img").first
            image.scroll_into_view_if_needed()
            expect(image).to_be_visible()
            size = image.evaluate("img => [img.naturalWidth, img.naturalHeight]")
            assert size[0] > 200 and size[1] > 100, size
            page.screenshot(path=str(OUT / "02-learning-curve.png"))

            # save from the UI, then read what the browser ran from disk
            page.keyboard.press("Control+s")
            page.wait_for_timeout(2000)
        finally:
            page.screenshot(path=str(OUT / "03-last.png"))
            browser.close()

    # the sessions API names the kernel the notebook ran on
    sessions = lab.api("sessions")
    assert [s["kernel"]["name"] for s in sessions] == [KERNEL_NAME], sessions  # type: ignore[index]
    nb = nbformat.read(str(lab.root / f"{NOTEBOOK}.ipynb"), as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert all(c.execution_count for c in code), "some cells were not run"
    errs = [o for c in code for o in c.outputs if o.output_type == "error"]
    assert errs == [], errs
    assert any("image/png" in o.get("data", {}) for c in code for o in c.outputs)
    assert nb.metadata.kernelspec.name == KERNEL_NAME
