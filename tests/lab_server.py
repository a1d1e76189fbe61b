"""Start a throw-away JupyterLab server on loopback and drive notebooks in it with playwright.

Used by ``tests/test_lab_widgets.py``. The server

* listens on a free port of 127.0.0.1 only, with no token (nothing else can reach it);
* serves a *copy* of ``book/`` (the chapters are stored without outputs; running them must
  not write outputs back), with autosave off as well, and beside each chapter its explorer
  cells alone (:func:`explorer_notebook`, ``<chapter>.explorers.ipynb``): a test runs those
  few cells, not the whole chapter, which nbmake has already run;
* keeps its settings, workspaces and runtime files in a temporary directory, so the
  user's own JupyterLab set-up is neither used nor changed;
* passes ``GRASPBOOK_TEST=1`` to its kernels (small workloads);
* is always stopped: SIGTERM, then SIGKILL to its process group (kernels included) if
  anything is still there.
"""

from __future__ import annotations

import ast
import contextlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from collections.abc import Iterator
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
START_TIMEOUT_S = 90
STOP_TIMEOUT_S = 15

# User settings for the server's private JupyterLab settings directory.
LAB_SETTINGS = {
    # never write the executed notebook back (the copy would not matter, but be quiet)
    "@jupyterlab/docmanager-extension/plugin": {"autosave": False},
    # every cell stays in the DOM, so prompts and widgets can be read off the page
    "@jupyterlab/notebook-extension/tracker": {"windowingMode": "none"},
    # no news or update checks over the (closed) network
    "@jupyterlab/apputils-extension/notification": {"fetchNews": "false",
                                                    "checkForUpdates": False},
}

# The notebook on display (other tabs stay in the DOM, hidden).
CURRENT_NOTEBOOK = ".jp-NotebookPanel:not(.lm-mod-hidden)"

# Progress of "Run All Cells" in the notebook on display: numbered prompts, running prompts,
# and the first traceback.
_RUN_STATE_JS = """() => {
  const nb = document.querySelector('.jp-NotebookPanel:not(.lm-mod-hidden)');
  if (!nb) return {total: 0, done: 0, running: 0, traceback: null};
  const prompts = Array.from(nb.querySelectorAll('.jp-CodeCell .jp-InputPrompt'))
    .map(p => p.textContent.trim());
  const tb = Array.from(nb.querySelectorAll('.jp-OutputArea-output'))
    .map(o => o.textContent).find(t => t.includes('Traceback (most recent call last)'));
  return {
    total: prompts.length,
    done: prompts.filter(t => /^\\[\\d+\\]:$/.test(t)).length,
    running: prompts.filter(t => t.includes('*')).length,
    traceback: tb ? tb.slice(0, 3000) : null,
  };
}"""


def _names(source: str, ctx) -> set[str]:
    """Names that ``source`` loads (``ast.Load``) or binds (``ast.Store`` and imports)."""
    tree = ast.parse(source)
    found = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ctx)}
    if ctx is ast.Store:
        for n in ast.walk(tree):
            if isinstance(n, ast.Import | ast.ImportFrom):
                found |= {(a.asname or a.name).split(".")[0] for a in n.names}
            elif isinstance(n, ast.FunctionDef | ast.ClassDef):
                found.add(n.name)
    return found


def explorer_notebook(chapter: dict, marker: str = "widgets.") -> dict:
    """``chapter`` cut down to its live explorers: the code cells that call ``widgets.``
    and, before them, the cells that bind a name those need (found by reading the code), in
    the chapter's order. Raises ``ValueError`` if the chapter has no explorer cell."""
    cells = [c for c in chapter["cells"] if c["cell_type"] == "code"]
    sources = ["".join(c["source"]) for c in cells]
    keep = {i for i, src in enumerate(sources) if marker in src}
    if not keep:
        raise ValueError(f"no code cell calls {marker}")
    needed = set().union(*(_names(sources[i], ast.Load) for i in keep))
    for i in range(max(keep), -1, -1):
        if i in keep or _names(sources[i], ast.Store) & needed:
            keep.add(i)
            needed |= _names(sources[i], ast.Load)
    return {**chapter, "cells": [dict(c, outputs=[], execution_count=None)
                                 for i, c in enumerate(cells) if i in keep]}


def explorer_name(chapter: str) -> str:
    """File name of the explorer notebook served beside ``chapter`` (``NN_x.ipynb``)."""
    return chapter.replace(".ipynb", ".explorers.ipynb")


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _write_settings(settings_dir: Path) -> None:
    for plugin, values in LAB_SETTINGS.items():
        path = settings_dir / f"{plugin}.jupyterlab-settings"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(values), encoding="utf-8")


def _stop(proc: subprocess.Popen) -> None:
    """SIGTERM (a clean shutdown that also stops the kernels), then SIGKILL to the whole
    process group if anything is left. (SIGINT asks for confirmation on a terminal and is
    ignored without one.)"""
    if proc.poll() is None:
        with contextlib.suppress(ProcessLookupError):
            proc.terminate()
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=STOP_TIMEOUT_S)
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)  # kernels that outlived the server
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(timeout=STOP_TIMEOUT_S)


@contextlib.contextmanager
def jupyter_lab(workdir: Path) -> Iterator[str]:
    """Run JupyterLab on a copy of ``book/`` inside ``workdir``; yield its base URL.

    The notebooks are served at ``<url>lab/tree/<name>.ipynb``. Raises ``RuntimeError``
    (with the server log) if the server does not answer within ``START_TIMEOUT_S``.
    """
    root = workdir / "book"
    shutil.copytree(REPO / "book", root, ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
    for path in sorted(root.glob("*.ipynb")):
        chapter = json.loads(path.read_text(encoding="utf-8"))
        with contextlib.suppress(ValueError):  # a chapter without live explorers
            (root / explorer_name(path.name)).write_text(
                json.dumps(explorer_notebook(chapter), indent=1), encoding="utf-8")
    home = workdir / "jupyter"
    _write_settings(home / "settings")
    port = free_port()
    url = f"http://127.0.0.1:{port}/"
    env = dict(os.environ)
    env.update(
        GRASPBOOK_TEST="1",
        JUPYTER_CONFIG_DIR=str(home / "config"),
        JUPYTER_RUNTIME_DIR=str(home / "runtime"),
        JUPYTERLAB_SETTINGS_DIR=str(home / "settings"),
        JUPYTERLAB_WORKSPACES_DIR=str(home / "workspaces"),
        PYTHONUNBUFFERED="1",
    )
    cmd = [
        sys.executable, "-m", "jupyterlab", "--no-browser",
        "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}", "--ServerApp.port_retries=0",
        "--IdentityProvider.token=", "--ServerApp.password=", f"--ServerApp.root_dir={root}",
        "--allow-root",
    ]
    log_path = workdir / "jupyter-lab.log"
    with open(log_path, "wb") as log:
        proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
    try:
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            if proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited ({proc.returncode}):\n"
                                   + log_path.read_text(errors="replace")[-4000:])
            try:
                with urllib.request.urlopen(url + "api/status", timeout=5) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError(f"jupyter lab did not answer on {url} in "
                                   f"{START_TIMEOUT_S} s:\n"
                                   + log_path.read_text(errors="replace")[-4000:])
            time.sleep(0.5)
        yield url
    finally:
        _stop(proc)


def record_foreign_requests(page, base_url: str) -> list[str]:
    """Record the requests ``page`` makes anywhere but the server at ``base_url``.

    (Recorded, not intercepted: with the sync API a route handler only runs while Python is
    inside a playwright call, so intercepted requests stall while a test polls the server.)
    """
    foreign: list[str] = []
    local = (base_url, base_url.replace("http:", "ws:"), "data:", "blob:", "about:")
    page.on("request", lambda r: None if r.url.startswith(local) else foreign.append(r.url))
    return foreign


def wait_for_kernel(page, base_url: str, notebook: str, timeout_s: float = 60) -> None:
    """Wait until the server has an idle kernel session for ``notebook`` (REST API)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        with contextlib.suppress(OSError, ValueError):
            with urllib.request.urlopen(base_url + "api/sessions", timeout=5) as r:
                for s in json.load(r):
                    if s.get("path") == notebook and s["kernel"]["execution_state"] == "idle":
                        return
        page.wait_for_timeout(500)  # not time.sleep: the page must keep running
    raise AssertionError(f"no idle kernel for {notebook} after {timeout_s} s")


def _run_all(page) -> None:
    page.locator(".lm-MenuBar-itemLabel", has_text="Run").first.click()
    page.locator(".lm-Menu-itemLabel", has_text="Run All Cells").first.click()


def open_and_run_all(page, base_url: str, notebook: str, timeout_s: float) -> dict:
    """Open ``notebook``, run all its cells and wait until each has run.

    Returns the final run state; raises ``AssertionError`` on a traceback or a timeout.
    "Run All Cells" is clicked again if nothing has started 10 s after a click (a click
    while the front end is still connecting to the kernel can be lost).
    """
    # ?reset: a fresh workspace, not the tabs a previous test left open
    page.goto(f"{base_url}lab/tree/{notebook}?reset", wait_until="domcontentloaded")
    page.locator(f"{CURRENT_NOTEBOOK} .jp-CodeCell").first.wait_for(timeout=60_000)
    wait_for_kernel(page, base_url, notebook)
    page.locator(f"{CURRENT_NOTEBOOK} .jp-Notebook-ExecutionIndicator[data-status='idle']"
                 ).first.wait_for(state="attached", timeout=60_000)
    _run_all(page)
    clicked = time.monotonic()
    deadline = clicked + timeout_s
    while True:
        state = page.evaluate(_RUN_STATE_JS)
        if state["traceback"]:
            raise AssertionError(f"a cell of {notebook} raised:\n{state['traceback']}")
        if state["total"] and state["done"] == state["total"]:
            return state
        now = time.monotonic()
        if now > deadline:
            raise AssertionError(f"{notebook}: only {state['done']} of {state['total']} cells "
                                 f"ran in {timeout_s} s ({state['running']} still running)")
        if state["done"] == state["running"] == 0 and now - clicked > 10:
            _run_all(page)
            clicked = now
        page.wait_for_timeout(250)


def _slider(page, explorer, label: str):
    return explorer.locator(".widget-slider",
                            has=page.locator(".widget-label", has_text=label)).first


def slider_value(page, explorer, label: str) -> str:
    """The readout of the explorer slider whose description is ``label``."""
    return _slider(page, explorer, label).locator(".widget-readout").inner_text()


def drag_slider(page, explorer, label: str, dx: float) -> None:
    """Drag the handle of the explorer slider whose description is ``label`` by ``dx`` px."""
    handle = _slider(page, explorer, label).locator(".noUi-handle").first
    handle.scroll_into_view_if_needed()
    box = handle.bounding_box()
    assert box, f"slider {label!r} has no visible handle"
    x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for i in range(1, 11):
        page.mouse.move(x + dx * i / 10, y)
    page.mouse.up()
