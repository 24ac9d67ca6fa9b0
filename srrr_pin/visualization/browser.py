"""Headless chromium: still frames of a page (a hung browser is killed with its process group and retried)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import tempfile
from pathlib import Path

from ..errors import SrrrPinError

CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--hide-scrollbars", "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
)

def find_chromium() -> str:
    """Path of a chromium executable: ``$SRRR_PIN_CHROMIUM``, ``chromium`` or ``chromium-browser`` on PATH."""
    for candidate in (os.environ.get("SRRR_PIN_CHROMIUM"), shutil.which("chromium"),
                      shutil.which("chromium-browser"), "/usr/bin/chromium"):
        if candidate and os.path.exists(candidate):
            return candidate
    raise SrrrPinError("chromium not found: install Debian's chromium (apt-get install chromium) "
                       "or set SRRR_PIN_CHROMIUM")


def render_png(url: str, png, width: int = 800, height: int = 600, budget_ms: int = 1000,
               timeout_s: float = 60.0, attempts: int = 3) -> Path:
    """Screenshot of a page in headless chromium (no network but 127.0.0.1; software WebGL).

    Parameters
    ----------
    url : str
        ``file://`` or ``http://127.0.0.1`` URL, or a local path, of the page, with
        its fragment (``#t=0.5``, ``#mode=2``).
    png : path
        Output image.
    width, height : int
        Window size (pixels).
    budget_ms : int
        Virtual time the page runs before the screenshot (ms).
    timeout_s : float
        Wall time one chromium run may take (s); a run takes a few seconds.
    attempts : int
        chromium runs tried, each with a fresh profile, before giving up.

    Raises
    ------
    RuntimeError
        chromium failed, or hung in every attempt.

    Notes
    -----
    A page applies its fragment once all its meshes are loaded (its body then
    carries ``data-srrr-ready="1"``); a budget of 1000 ms is plenty for the
    pages written here.  (chromium's ``--dump-dom`` would show that attribute,
    but together with ``--screenshot`` it can hang when the budget is short.)
    Headless chromium also hangs now and then on a loaded machine (seen once in
    CI: a run that normally takes seconds did not end in 90 s); such a run is
    killed and retried.
    """
    png = Path(png)
    if "://" not in url:
        path, _, fragment = str(url).partition("#")
        url = Path(path).resolve().as_uri() + (f"#{fragment}" if fragment else "")
    chromium = find_chromium()
    for attempt in range(1, max(1, attempts) + 1):
        png.unlink(missing_ok=True)
        with tempfile.TemporaryDirectory(prefix="srrr-chromium-") as profile:
            cmd = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={width},{height}",
                   f"--virtual-time-budget={int(budget_ms)}", f"--screenshot={png.resolve()}", url]
            # a session of its own, so that a hung run is killed with its renderer and GPU processes
            proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                    start_new_session=True)
            try:
                _, stderr = proc.communicate(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.communicate()
                if attempt < attempts:
                    continue
                raise RuntimeError(f"chromium hung: no screenshot of {url} within {timeout_s} s, "
                                   f"{attempts} attempts") from None
        if proc.returncode != 0 or not png.exists():
            raise RuntimeError(f"chromium failed ({proc.returncode}): {stderr[-2000:]}")
        return png
