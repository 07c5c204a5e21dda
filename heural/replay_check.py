"""`python -m heural.replay_check FILE.rrd [--screenshot PNG]`: does Rerun's web viewer show the robots?

The native viewer draws black frames on a machine without a GPU; the web viewer renders in
headless Chromium on its software rasterizer (SwiftShader, through WebGL 2). So this serves the
recording with the installed rerun (`rerun --serve-web`, on free localhost ports), opens the
viewer in the system's Chromium, driven through Playwright, waits until the viewer has drawn the
floor and stopped changing, and judges the last screenshot by its pixels (heural.replay_view):
exit 0 when the floor view shows robots, 1 when it does not (or the viewer never drew the floor
within --timeout), 2 on bad input. The viewer follows the recording as it streams in, so it
settles on the episode's last step.

Nothing comes from outside the machine: the viewer is the one the rerun package serves, the
browser resolves no name but localhost, and the server, its analytics off, resolves none. The
requests the page makes elsewhere (its loading screen asks for a web font; the viewer draws with
fonts of its own) are refused and counted. Chromium is started here, in its own session like the
server, so that both are stopped, their children with them, however the check ends; a watchdog
stops them at --timeout even while a call into the browser hangs.
"""

import base64
import io
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import quote, urlsplit

import matplotlib.image as mpimg

from heural.errors import ConfigError, OneLineParser, exit_code
from heural.files import atomic_write_bytes
from heural.replay_view import FloorView, look

# The page's size: the floor view is then about 670 pixels square.
VIEWPORT = {"width": 1600, "height": 900}
# Seconds between two screenshots; two equal ones in a row mean the viewer has settled.
POLL = 2.0
# Seconds for the server and the browser to start listening.
START = 30.0
LOCAL_HOSTS = ("127.0.0.1", "localhost")
# The Chromium command's names on Debian and elsewhere.
CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")


class BrowserMissing(ConfigError):
    """No Chromium, or no Playwright, to look with."""


def find_chromium(given: str | None) -> str:
    found = shutil.which(given) if given else next(filter(None, map(shutil.which, CHROMIUM_NAMES)), None)
    if not found:
        raise BrowserMissing(f"no Chromium found ({given or ', '.join(CHROMIUM_NAMES)}); give one with --chromium")
    return found


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_until(ready, process: subprocess.Popen, what: str, log: Path) -> None:
    """Poll `ready()` until it holds; if `process` ends first or START s pass, one line: `what` and its log's last line."""
    deadline = time.monotonic() + START
    while not ready():
        if process.poll() is not None or time.monotonic() > deadline:
            last = log.read_text(errors="replace").strip().splitlines()[-1:] if log.exists() else []
            raise ConfigError(f"{what} did not start: {last[0] if last else 'no output'}")
        time.sleep(0.1)


def _listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


class Processes:
    """The server and the browser, each started in a session of its own; `stop()` ends each whole group once."""

    def __init__(self):
        self.started: list[subprocess.Popen] = []
        self.lock = threading.Lock()

    def start(self, command: list[str], log: Path, env: dict | None = None) -> subprocess.Popen:
        with open(log, "wb") as out:
            process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT,
                                       env=env, start_new_session=True)
        self.started.append(process)
        return process

    def stop(self) -> None:
        with self.lock:
            for process in self.started:
                _signal_group(process, signal.SIGTERM)
            for process in self.started:
                try:
                    process.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    _signal_group(process, signal.SIGKILL)
                    process.wait()


def _signal_group(process: subprocess.Popen, signum: int) -> None:
    """Signal the process's whole group: also when it has ended, its children (Chromium's renderers) may not have."""
    try:
        os.killpg(process.pid, signum)
    except ProcessLookupError:
        pass


def serve(rrd: Path, processes: Processes, folder: Path) -> tuple[str, str]:
    """Serve `rrd` with the installed rerun: (the viewer's page, which the recording's address, quoted, completes;
    the recording's address).

    The viewer draws with WebGL 2 straight away: headless Chromium offers WebGPU no adapter, and the
    viewer would ask first. The server reads its config from a folder of its own (XDG_CONFIG_HOME),
    whose analytics are off: with the user's, it looks up its analytics host on starting.
    """
    web, grpc = free_port(), free_port()
    log = folder / "rerun.log"
    analytics = folder / "config" / "rerun" / "analytics.json"
    analytics.parent.mkdir(parents=True)
    analytics.write_text(json.dumps({"analytics_enabled": False, "analytics_id": "0" * 32, "metadata": {},
                                     "config_file_path": str(analytics), "data_dir_path": str(folder / "data")}))
    server = processes.start([sys.executable, "-m", "rerun_cli", "--serve-web", str(rrd), "--bind", "127.0.0.1",
                              "--web-viewer-port", str(web), "--port", str(grpc)], log,
                             env={**os.environ, "XDG_CONFIG_HOME": str(folder / "config")})
    _wait_until(lambda: _listening(web) and _listening(grpc), server, "rerun --serve-web", log)
    return f"http://127.0.0.1:{web}/?renderer=webgl&hide_welcome_screen&url=", f"rerun+http://127.0.0.1:{grpc}/relay"


def launch(chromium: str, processes: Processes, folder: Path) -> str:
    """Start headless Chromium, resolving no name but localhost; its DevTools address.

    No GPU flag: headless, Chromium draws WebGL 2 on ANGLE over SwiftShader by itself. `--no-sandbox`,
    as Playwright's own launch passes it: Chromium refuses its sandbox to root, and the page is the
    viewer served here.
    """
    profile = folder / "profile"
    log = folder / "chromium.log"
    browser = processes.start([
        chromium, "--headless", "--no-sandbox", f"--user-data-dir={profile}",
        "--remote-debugging-port=0", "--no-first-run", "--no-default-browser-check", "--disable-background-networking",
        "--disable-component-update", "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE localhost, EXCLUDE 127.0.0.1",
        f"--window-size={VIEWPORT['width']},{VIEWPORT['height']}", "about:blank"], log)
    port_file = profile / "DevToolsActivePort"
    _wait_until(lambda: port_file.exists() and port_file.read_text().strip(), browser, "Chromium", log)
    return f"http://127.0.0.1:{port_file.read_text().split()[0]}"


@dataclass
class Seen:
    """What the check saw: the last screenshot and what it shows, whether the viewer had settled, what was
    refused, and the seconds after which the watchdog stopped it (None when it ended by itself)."""

    view: FloorView | None = None
    png: bytes | None = None
    settled: bool = False
    refused: list[str] = field(default_factory=list)
    stopped: float | None = None


def watch(page_url: str, devtools: str, deadline: float, seen: Seen) -> None:
    """Open the viewer and screenshot it every POLL s into `seen`, until two in a row are equal and show
    the floor, or the deadline passes.

    Screenshots go through the DevTools protocol: Playwright's own wait for the page's fonts first,
    and a viewer busy loading a long episode holds that wait up for minutes.
    """
    from playwright.sync_api import sync_playwright

    def route(request_route):
        if urlsplit(request_route.request.url).hostname in LOCAL_HOSTS:
            request_route.continue_()
        else:
            seen.refused.append(request_route.request.url)
            request_route.abort()

    with sync_playwright() as playwright:
        browser = playwright.chromium.connect_over_cdp(devtools, timeout=START * 1000)
        context = browser.new_context(viewport=VIEWPORT)
        context.route("**/*", route)
        page = context.new_page()
        page.goto(page_url, timeout=max(deadline - time.monotonic(), 1) * 1000)
        session = context.new_cdp_session(page)
        while not seen.settled and time.monotonic() < deadline:
            time.sleep(POLL)
            png = base64.b64decode(session.send("Page.captureScreenshot", {"format": "png"})["data"])
            seen.settled = png == seen.png and seen.view.box is not None
            if png != seen.png:
                seen.view, seen.png = look(mpimg.imread(io.BytesIO(png), format="png")), png
        browser.close()


def check(rrd: Path, screenshot: Path | None, timeout: float, chromium: str | None) -> Seen:
    """Serve `rrd`, open it in Chromium and look until the viewer settles or `timeout` s pass."""
    if not rrd.is_file():
        raise ConfigError(f"{rrd}: no such file")
    if rrd.suffix != ".rrd":
        raise ConfigError(f"{rrd}: not a Rerun recording (.rrd)")
    if timeout <= 0:
        raise ConfigError(f"--timeout {timeout:g}: must be positive")
    chromium = find_chromium(chromium)
    try:
        import playwright  # noqa: F401
    except ImportError:
        raise BrowserMissing("Playwright is not installed: pip install 'heural[browser]'") from None
    seen, processes = Seen(), Processes()
    watchdog = threading.Timer(timeout, processes.stop)
    deadline = time.monotonic() + timeout
    with tempfile.TemporaryDirectory(prefix="heural-replay-check-") as folder:
        watchdog.start()
        try:
            viewer, recording = serve(rrd, processes, Path(folder))
            devtools = launch(chromium, processes, Path(folder))
            watch(viewer + quote(recording, safe=""), devtools, deadline, seen)
        except Exception:  # the watchdog's stop shows as whatever the browser's driver or the start raises then
            if time.monotonic() < deadline:
                raise
            seen.stopped = timeout
        finally:
            watchdog.cancel()
            processes.stop()
    if screenshot is not None and seen.png is not None:
        atomic_write_bytes(screenshot, seen.png)
    return seen


def verdict(seen: Seen) -> tuple[int, str]:
    """(exit code, the line saying what the viewer showed)."""
    refused = f"; refused {len(seen.refused)} request(s) beyond localhost" if seen.refused else ""
    settled = "" if seen.settled else " (the viewer had not settled" + (
        f", stopped at --timeout {seen.stopped:g} s)" if seen.stopped else ")")
    if seen.view is None or seen.view.box is None:
        return 1, f"no robots: the viewer drew no floor{settled}{refused}"
    box = seen.view.box
    where = f"the floor view ({box.right - box.left} x {box.bottom - box.top} px)"
    found = f"{seen.view.robots} robot discs ({seen.view.robot_pixels} robot-coloured pixels) in {where}"
    if seen.view.robots_seen:
        return 0, f"robots seen: {found}{settled}{refused}"
    return 1, f"no robots: {found}{settled}{refused}"


def main(argv: list[str] | None = None) -> int:
    parser = OneLineParser(prog="python -m heural.replay_check", description=__doc__.splitlines()[0])
    parser.add_argument("rrd", type=Path, help="a Rerun recording, e.g. runs/.../episode.rrd")
    parser.add_argument("--screenshot", type=Path, help="write the last screenshot here (PNG)")
    parser.add_argument("--timeout", type=float, default=300.0,
                        help="seconds for the whole check (default 300: an episode of 5,000 steps takes 3 minutes here)")
    parser.add_argument("--chromium", help="the Chromium to drive (default: chromium on PATH)")
    args = parser.parse_args(argv)
    seen = []
    if code := exit_code(lambda: seen.append(check(args.rrd, args.screenshot, args.timeout, args.chromium))):
        return code
    code, line = verdict(seen[0])
    print(line)
    return code


if __name__ == "__main__":
    sys.exit(main())
