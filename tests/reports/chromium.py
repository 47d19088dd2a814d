"""A real headless browser for the tests: Chromium from the system's packages, driven over CDP.

The DevTools protocol runs over ``--remote-debugging-pipe`` (JSON messages separated by NUL on
file descriptors 3 and 4), so no websocket client and no Python dependency are needed.
``.ci/run`` installs Chromium where it is missing.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
import subprocess
import tempfile
import time


def executable() -> str | None:
    return next((found for name in ("chromium", "chromium-browser") if (found := shutil.which(name))), None)


class Browser:
    """``with Browser() as b: b.evaluate(url, js)`` — the value of ``js`` once ``url`` has loaded."""

    def __init__(self, timeout_s: float = 30.0):
        self.timeout_s = timeout_s
        self.next_id = 0
        self.buffer = b""

    def __enter__(self) -> Browser:
        exe = executable()
        if exe is None:
            raise RuntimeError("no chromium on PATH: apt-get install chromium (.ci/run does)")
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()
        # above 4, so that putting them on 3 and 4 in the child cannot overwrite one with the other
        to_child_r, from_child_w = (self._high(fd) for fd in (to_child_r, from_child_w))
        self.profile = tempfile.mkdtemp(prefix="flightsim-chromium-")

        def wire():  # the child reads commands on fd 3 and writes answers on fd 4
            os.dup2(to_child_r, 3)
            os.dup2(from_child_w, 4)

        self.process = subprocess.Popen(
            [
                exe,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--remote-debugging-pipe",
                "--no-first-run",
                f"--user-data-dir={self.profile}",
                "about:blank",
            ],
            preexec_fn=wire,  # dup2 makes 3 and 4 inheritable; every other pipe end closes on exec
            close_fds=False,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        return self

    @staticmethod
    def _high(fd: int) -> int:
        high = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10)
        os.close(fd)
        return high

    def __exit__(self, *exc) -> None:
        # Closed as a user closes it: killed, Chromium left its profile's files behind and a
        # singleton folder in /tmp (org.chromium.Chromium.*) for every run of the suite.
        with contextlib.suppress(OSError, RuntimeError, TimeoutError):  # it answers by closing the pipe
            self.send("Browser.close")
        try:
            self.process.wait(timeout=self.timeout_s)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()
        os.close(self.to_child)
        os.close(self.from_child)
        shutil.rmtree(self.profile, ignore_errors=True)

    def send(self, method: str, session: str | None = None, **params) -> dict:
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params}
        if session:
            message["sessionId"] = session
        os.write(self.to_child, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + self.timeout_s
        while time.monotonic() < deadline:
            while b"\0" in self.buffer:
                raw, self.buffer = self.buffer.split(b"\0", 1)
                answer = json.loads(raw)
                if answer.get("id") == self.next_id:
                    if "error" in answer:
                        raise RuntimeError(f"{method}: {answer['error']}")
                    return answer["result"]
            chunk = os.read(self.from_child, 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed the pipe")
            self.buffer += chunk
        raise TimeoutError(method)

    def evaluate(self, url: str, expression: str) -> object:
        """Open ``url`` in a new tab, wait for its load event, return ``expression``'s value."""
        target = self.send("Target.createTarget", url=url)["targetId"]
        session = self.send("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        ready = (
            "new Promise(done => { const go = () => done(location.href);"
            " if (document.readyState === 'complete') go(); else addEventListener('load', go); })"
        )
        deadline = time.monotonic() + self.timeout_s
        while self._value(session, ready) != url:
            if time.monotonic() > deadline:
                raise TimeoutError(url)
            time.sleep(0.05)
        return self._value(session, expression)

    def _value(self, session: str, expression: str) -> object:
        answer = self.send(
            "Runtime.evaluate", session, expression=expression, awaitPromise=True, returnByValue=True
        )
        if "exceptionDetails" in answer:
            raise RuntimeError(answer["exceptionDetails"])
        return answer["result"].get("value")
