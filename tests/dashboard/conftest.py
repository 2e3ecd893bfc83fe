"""Fixtures of the dashboard tests: ``hydrorig dashboard`` on a free loopback port, and a page
of it in headless Chromium (Debian's ``chromium``, driven by Playwright's Python driver; no
browser download).  The browser tests skip where Chromium is not installed."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]

#: bounded waits (s): the server's start, the first run and any run (each may compile a kernel of the engine)
START_S, FIRST_RUN_S, RUN_S = 120.0, 300.0, 120.0


def chromium_path() -> str | None:
    for p in ("/usr/bin/chromium", shutil.which("chromium") or "", shutil.which("chromium-browser") or ""):
        if p and Path(p).exists():
            return p
    return None


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def answers(url: str, timeout: float = 5.0) -> int:
    """The HTTP status of ``url`` (0 when nothing answers)."""
    try:
        with urllib.request.urlopen(url, timeout=timeout) as r:
            return r.status
    except Exception:
        return 0


class Server:
    def __init__(self, port: int, proc: subprocess.Popen, log: Path):
        self.port, self.proc, self.log = port, proc, log
        self.url = f"http://127.0.0.1:{port}/"

    def alive(self) -> bool:
        """The server process runs and serves the page (a new session: it may take a while)."""
        return self.proc.poll() is None and answers(self.url, timeout=60.0) == 200

    def log_tail(self) -> str:
        try:
            return self.log.read_text(errors="replace")[-4000:]
        except OSError:
            return ""


@pytest.fixture(scope="session")
def dashboard_server(tmp_path_factory):
    """``hydrorig dashboard --port P --no-browser`` in its own process, stopped at the end."""
    if chromium_path() is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    d = tmp_path_factory.mktemp("dashboard-server")
    log = d / "server.log"
    port = free_port()
    fh = open(log, "w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "hydrorig.cli.main", "dashboard", "--port", str(port), "--no-browser"],
        stdout=fh,
        stderr=subprocess.STDOUT,
        cwd=d,
        env={**os.environ, "PYTHONUNBUFFERED": "1"},
    )
    server = Server(port, proc, log)
    try:
        deadline = time.monotonic() + START_S
        while time.monotonic() < deadline and proc.poll() is None:
            if answers(server.url + "liveness", timeout=5.0) == 200:  # no session made by asking
                break
            time.sleep(0.3)
        else:
            pytest.fail(f"the dashboard did not answer within {START_S:.0f} s:\n{server.log_tail()}")
        yield server
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=15)
        fh.close()


@pytest.fixture(scope="session")
def browser():
    exe = chromium_path()
    if exe is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=exe, args=CHROMIUM_FLAGS, timeout=60_000)
        try:
            yield b
        finally:
            b.close()


class Page:
    """One browser session of the dashboard, with the helpers the tests use."""

    def __init__(self, page, server: Server):
        self.page, self.server = page, server
        self.outside: list[str] = []

    # what the page shows
    def run_no(self) -> int:
        return int(
            self.page.evaluate(
                "() => { const d = window.Bokeh && Bokeh.documents[0]; const s = d && d.get_model_by_name('hr-src');"
                " return s && s.tags.length ? s.tags[0] : 0 }"
            )
        )

    def data(self, name: str = "hr-src", column: str = "motor_speed_rad_s") -> list[float]:
        return self.page.evaluate(
            "([n, c]) => Array.from(Bokeh.documents[0].get_model_by_name(n).data[c] || [])", [name, column]
        )

    def metric(self, key: str) -> float:
        v = self.page.locator(f"[data-metric='{key}']").first.get_attribute("data-value", timeout=10_000)
        return float(v)

    def error(self, fid: str, contains: str = "") -> str:
        """The message beside field ``fid`` (waiting, bounded, for one that contains ``contains``)."""
        from playwright.sync_api import expect

        loc = self.page.locator(f".hr-err-{fid} .msg").first
        loc.wait_for(state="visible", timeout=RUN_S * 1000)
        if contains:
            expect(loc).to_contain_text(contains, timeout=RUN_S * 1000)
        return loc.inner_text()

    def errors_shown(self) -> list[str]:
        loc = self.page.locator(".hr-err .msg")
        return [loc.nth(i).inner_text() for i in range(loc.count()) if loc.nth(i).is_visible()]

    # waiting
    def wait_run(self, after: int, timeout: float = RUN_S) -> int:
        """Wait (bounded) for a run newer than number ``after`` to be drawn; its number."""
        from playwright.sync_api import TimeoutError as PlaywrightTimeout

        try:
            self.page.wait_for_function(
                "(n) => { const s = Bokeh.documents[0].get_model_by_name('hr-src'); return s.tags.length && s.tags[0] > n }",
                arg=after,
                timeout=timeout * 1000,
            )
        except PlaywrightTimeout:
            status = self.page.locator(".hr-status span").first.inner_text(timeout=2000)
            pytest.fail(
                f"no new run within {timeout:.0f} s after run {after} (page: {status!r}; "
                f"messages: {self.errors_shown()}); server log:\n{self.server.log_tail()}"
            )
        return self.run_no()

    # changing fields
    def field(self, fid: str, tag: str = "input"):
        return self.page.locator(f".hr-f-{fid} {tag}").first

    def type(self, fid: str, text: str, tag: str = "input") -> None:
        f = self.field(fid, tag)
        f.fill(text)
        if tag == "textarea":
            f.blur()
        else:
            f.press("Enter")

    def set_and_wait(self, fid: str, text: str, tag: str = "input") -> int:
        n = self.run_no()
        self.type(fid, text, tag)
        return self.wait_run(n)

    def click(self, css: str) -> None:
        self.page.locator(css).first.click()


@pytest.fixture()
def dash(browser, dashboard_server):
    """A fresh page (a new session) of the running dashboard, its first run drawn."""
    ctx = browser.new_context(viewport={"width": 1400, "height": 1000}, accept_downloads=True)
    page = ctx.new_page()
    p = Page(page, dashboard_server)
    # the page is local: nothing may be fetched from anywhere else
    page.route(
        "**/*",
        lambda route: (
            route.continue_()
            if route.request.url.startswith(("http://127.0.0.1", "ws://127.0.0.1", "data:", "blob:"))
            else (p.outside.append(route.request.url), route.abort())
        ),
    )
    page.goto(dashboard_server.url, timeout=START_S * 1000)
    page.wait_for_function(
        "() => { const d = window.Bokeh && Bokeh.documents[0]; const s = d && d.get_model_by_name('hr-src');"
        " return s && s.tags.length && s.tags[0] >= 1 }",
        timeout=FIRST_RUN_S * 1000,
    )
    try:
        yield p
    finally:
        ctx.close()
