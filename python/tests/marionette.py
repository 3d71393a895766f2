"""A minimal client of Marionette, Firefox's own remote-control protocol (length-prefixed JSON
over a loopback TCP socket), enough to load a page and run script in it: Debian packages no
geckodriver for selenium to drive Firefox with."""

from __future__ import annotations

import json
import socket
import subprocess
import tempfile
import time
from typing import Any, List


class Firefox:
    """A headless Firefox on its own profile, with Marionette on 127.0.0.1:`port`."""

    def __init__(self, binary: str, port: int = 2828, timeout_s: float = 30.0):
        self._profile = tempfile.TemporaryDirectory()
        prefs = f'user_pref("marionette.port", {port});\n'
        with open(f"{self._profile.name}/user.js", "w") as f:
            f.write(prefs)
        self._process = subprocess.Popen(
            [binary, "--headless", "--marionette", "--no-remote", "--profile",
             self._profile.name], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                self._socket = socket.create_connection(("127.0.0.1", port), timeout=timeout_s)
                break
            except OSError:
                if time.monotonic() > deadline or self._process.poll() is not None:
                    self.close()
                    raise RuntimeError(f"{binary}: Marionette did not answer on port {port}")
                time.sleep(0.2)
        self._stream = self._socket.makefile("rb")
        self._id = 0
        self._read()  # the server's hello
        self.command("WebDriver:NewSession", {"capabilities": {}})

    def _read(self) -> Any:
        length = b""
        while not length.endswith(b":"):
            byte = self._stream.read(1)
            if not byte:
                raise RuntimeError("Marionette closed the connection")
            length += byte
        return json.loads(self._stream.read(int(length[:-1])))

    def command(self, name: str, params: dict) -> Any:
        self._id += 1
        body = json.dumps([0, self._id, name, params]).encode()
        self._socket.sendall(str(len(body)).encode() + b":" + body)
        _, _, error, result = self._read()
        if error:
            raise RuntimeError(f"{name}: {error}")
        return result

    def get(self, url: str) -> None:
        self.command("WebDriver:Navigate", {"url": url})

    def execute(self, script: str, *args: Any) -> Any:
        return self.command("WebDriver:ExecuteScript", {"script": script, "args": list(args)})["value"]

    def close(self) -> None:
        try:
            if hasattr(self, "_socket"):
                self.command("WebDriver:DeleteSession", {})
                self._socket.close()
        except (OSError, RuntimeError):
            pass
        self._process.terminate()
        try:
            self._process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self._process.kill()
        self._profile.cleanup()
