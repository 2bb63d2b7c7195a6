"""Load a page in headless Chromium over the DevTools protocol (a pipe, no port, no network).

:func:`load_page` starts the browser with a fresh profile, opens the page, collects every
console error, uncaught exception and error log entry (e.g. a resource that failed to
load), evaluates expressions in the page and takes a screenshot.
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import select
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--remote-debugging-pipe")
NAMES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


def find_browser() -> str | None:
    """The path of a Chromium-like browser, or None."""
    for name in NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


@dataclass
class Loaded:
    """What loading a page gave."""

    errors: list[str] = field(default_factory=list)
    values: dict[str, Any] = field(default_factory=dict)
    screenshot: bytes = b""


class _Pipe:
    def __init__(self, proc: subprocess.Popen, write_fd: int, read_fd: int) -> None:
        self.proc, self.write_fd, self.read_fd = proc, write_fd, read_fd
        self.buffer = b""
        self.next_id = 0
        self.events: list[dict[str, Any]] = []

    def send(self, method: str, params: dict | None = None, session: str | None = None,
             timeout: float = 60.0) -> dict[str, Any]:
        self.next_id += 1
        message: dict[str, Any] = {"id": self.next_id, "method": method,
                                   "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self.write_fd, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            for reply in self._read(deadline):
                if reply.get("id") == self.next_id:
                    if "error" in reply:
                        raise RuntimeError(f"{method}: {reply['error']}")
                    return reply.get("result", {})
                self.events.append(reply)

    def wait_event(self, method: str, timeout: float = 60.0) -> None:
        deadline = time.monotonic() + timeout
        while not any(e.get("method") == method for e in self.events):
            self.events += self._read(deadline)

    def _read(self, deadline: float) -> list[dict[str, Any]]:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("the browser did not answer")
        ready, _, _ = select.select([self.read_fd], [], [], left)
        if not ready:
            raise TimeoutError("the browser did not answer")
        chunk = os.read(self.read_fd, 1 << 20)
        if not chunk:
            raise RuntimeError(f"the browser closed the pipe (exit {self.proc.poll()})")
        self.buffer += chunk
        *messages, self.buffer = self.buffer.split(b"\0")
        return [json.loads(m) for m in messages if m]


def _errors(events: list[dict[str, Any]]) -> list[str]:
    out = []
    for e in events:
        method, p = e.get("method"), e.get("params", {})
        if method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
            out.append("console: " + " ".join(str(a.get("value", a.get("description")))
                                              for a in p.get("args", [])))
        elif method == "Runtime.exceptionThrown":
            out.append("exception: " + str(p.get("exceptionDetails", {}).get("text")))
        elif method == "Log.entryAdded" and p.get("entry", {}).get("level") == "error":
            entry = p["entry"]
            out.append(f"log ({entry.get('source')}): {entry.get('text')} {entry.get('url', '')}")
    return out


def load_page(path: Path, *, width: int = 1280, height: int = 900,
              evaluate: dict[str, str] | None = None, browser: str | None = None) -> Loaded:
    """Open ``path`` in headless Chromium and report what happened.

    Parameters
    ----------
    path : Path
        The HTML file.
    width, height : int
        Viewport, CSS pixels (the screenshot has this size).
    evaluate : dict of str to str
        Name -> JavaScript expression evaluated after the load (value returned by value).
    browser : str, optional
        Executable; :func:`find_browser` by default.

    """
    exe = browser or find_browser()
    if exe is None:
        raise FileNotFoundError("no Chromium")
    cmd_read, cmd_write = os.pipe()
    resp_read, resp_write = os.pipe()

    def _fds() -> None:  # the browser reads commands on fd 3 and answers on fd 4
        read, write = os.dup(cmd_read), os.dup(resp_write)  # out of the way of 3 and 4
        os.dup2(read, 3, inheritable=True)
        os.dup2(write, 4, inheritable=True)

    with tempfile.TemporaryDirectory(prefix="chromium-profile-") as profile:
        proc = subprocess.Popen([exe, *FLAGS, f"--user-data-dir={profile}", "about:blank"],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, preexec_fn=_fds, close_fds=False)
        os.close(cmd_read)
        os.close(resp_write)
        pipe = _Pipe(proc, cmd_write, resp_read)
        try:
            return _drive(pipe, path, width, height, evaluate or {})
        finally:
            with contextlib.suppress(RuntimeError, TimeoutError, OSError):
                pipe.send("Browser.close", timeout=10)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            os.close(cmd_write)
            os.close(resp_read)


def _drive(pipe: _Pipe, path: Path, width: int, height: int, evaluate: dict[str, str]
           ) -> Loaded:
    targets = pipe.send("Target.getTargets")["targetInfos"]
    page = next(t for t in targets if t["type"] == "page")
    session = pipe.send("Target.attachToTarget", {"targetId": page["targetId"],
                                                  "flatten": True})["sessionId"]
    for domain in ("Page", "Runtime", "Log"):
        pipe.send(f"{domain}.enable", session=session)
    pipe.send("Emulation.setDeviceMetricsOverride", {"width": width, "height": height,
                                                     "deviceScaleFactor": 1,
                                                     "mobile": False}, session=session)
    pipe.events.clear()
    pipe.send("Page.navigate", {"url": Path(path).resolve().as_uri()}, session=session)
    pipe.wait_event("Page.loadEventFired")
    loaded = Loaded()
    for name, expression in evaluate.items():
        result = pipe.send("Runtime.evaluate", {"expression": expression,
                                                "returnByValue": True}, session=session)
        loaded.values[name] = result["result"].get("value")
    shot = pipe.send("Page.captureScreenshot", {"format": "png"}, session=session)
    loaded.screenshot = base64.b64decode(shot["data"])
    time.sleep(0.2)  # late log entries
    with contextlib.suppress(TimeoutError):  # a round trip: late events come in first
        pipe.send("Runtime.evaluate", {"expression": "1"}, session=session, timeout=5)
    loaded.errors = _errors(pipe.events)
    return loaded


# --- what the tests check of a report page -------------------------------------------
class _Refs(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []
        self.tags: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        self.tags.add(tag)
        self.refs += [v or "" for k, v in attrs if k in ("src", "href", "srcset", "poster")]


def assert_self_contained(text: str) -> None:
    """No script, no stylesheet link, no reference that is not a data URI or a fragment."""
    refs = _Refs()
    refs.feed(text)
    assert not refs.tags & {"script", "link", "iframe", "object", "embed"}, refs.tags
    assert all(r.startswith(("data:", "#")) for r in refs.refs), \
        [r[:60] for r in refs.refs if not r.startswith(("data:", "#"))]
    assert "url(" not in text.split("</style>")[0]  # the style fetches nothing
    assert "@import" not in text


def assert_renders(path: Path, *, width: int = 1280, height: int = 900) -> Loaded:
    """Load the page in Chromium: no error, every image decoded, a screenshot not blank."""
    import io

    import numpy as np
    from PIL import Image

    loaded = load_page(path, width=width, height=height, evaluate={
        "images": "Array.from(document.images).map(i => i.complete && i.naturalWidth > 0)",
        "tables": "document.querySelectorAll('table').length",
        "title": "document.title"})
    assert loaded.errors == []
    assert loaded.values["images"] and all(loaded.values["images"])
    assert loaded.values["tables"] >= 1 and loaded.values["title"]
    with Image.open(io.BytesIO(loaded.screenshot)) as shot:
        assert shot.size == (width, height)
        pixels = np.asarray(shot.convert("L"), dtype=float)
    assert pixels.std() > 10  # text and tables, not a blank page
    assert (pixels < 128).mean() > 0.005
    return loaded
