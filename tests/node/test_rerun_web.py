"""The served Rerun web viewer (`RerunStream` mode ``serve``): loopback only, stopped, and
rendering the rotor in a real browser.

The viewer binary of the rerun-sdk wheel serves a short run on free ports. Its listening
sockets (``/proc/net/tcp*``) are on 127.0.0.1 only and a connection through the machine's
other addresses is refused; close (and garbage collection without close) stops its process
group. Headless Debian chromium, driven by playwright's sync API (``executable_path``: no
browser download), opens the web address and waits until the blade's line colour shows in
the 3-D view, which the loading screen does not have (a plain ``chromium --screenshot``
catches only the loading screen). Skipped only when /usr/bin/chromium is missing (``make
test`` installs it as root).
"""

from __future__ import annotations

import gc
import io
import math
import os
import socket
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from rotor_sim_node.rerun_stream import BLADE_COLOR, RerunStream
from solver.simulation import Inputs, Outputs, RotorSimulation

PRESET = "stiff-inplane-1rev-absorber"
CHROMIUM = Path("/usr/bin/chromium")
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
RENDER_TIMEOUT_S = 120.0
VIEWPORT = {"width": 1280, "height": 720}


def _serve(n_steps: int = 45) -> RerunStream:
    sim = RotorSimulation.from_preset(PRESET, 4.0, changes={"aerodynamics.enabled": False})
    stream = RerunStream(sim, "serve", web_port=0, grpc_port=0)
    out: Outputs | None = None
    for k in range(n_steps):
        out = sim.step(Inputs(collective_rad=math.radians(6.0)) if k == 0 else Inputs(), out)
        stream.log_step(out)
    stream.flush()
    return stream


def _gone(pid: int) -> bool:
    """No process left in the process group ``pid``."""
    try:
        os.killpg(pid, 0)
    except ProcessLookupError:
        return True
    return False


@pytest.fixture
def served() -> Iterator[RerunStream]:
    """A short run served on free ports; stopped (whole process group) afterwards."""
    stream = _serve()
    pid = stream.viewer_pid
    assert pid is not None
    try:
        yield stream
    finally:
        stream.close()
        assert _gone(pid), "the viewer's process group outlived close()"


def _ports(stream: RerunStream) -> tuple[int, int]:
    server = stream._server
    assert server is not None
    return server.web_port, server.grpc_port


def _listening_addresses(port: int) -> set[str]:
    """Local addresses of the LISTEN sockets on ``port`` (/proc/net/tcp and tcp6)."""
    found = set()
    for table, family in (("/proc/net/tcp", socket.AF_INET), ("/proc/net/tcp6", socket.AF_INET6)):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            address, port_hex = fields[1].split(":")
            if int(port_hex, 16) != port or fields[3] != "0A":  # 0A: LISTEN
                continue
            raw = bytes.fromhex(address)
            if family == socket.AF_INET:
                raw = raw[::-1]  # little-endian u32
            else:
                raw = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
            found.add(socket.inet_ntop(family, raw))
    return found


def _other_addresses() -> list[str]:
    """This machine's IPv4 addresses other than loopback (may be none)."""
    addresses = set()
    try:
        for info in socket.getaddrinfo(socket.gethostname(), None, socket.AF_INET):
            addresses.add(str(info[4][0]))
    except OSError:
        pass
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("10.255.255.255", 1))  # no packet sent: picks the outgoing address
            addresses.add(s.getsockname()[0])
        except OSError:
            pass
    return sorted(a for a in addresses if not a.startswith("127."))


def test_viewer_listens_on_loopback_only(served: RerunStream) -> None:
    for port in _ports(served):
        assert _listening_addresses(port) == {"127.0.0.1"}, port
        socket.create_connection(("127.0.0.1", port), timeout=2.0).close()
        for address in _other_addresses():
            with pytest.raises(OSError):
                socket.create_connection((address, port), timeout=2.0).close()
    web_port, grpc_port = _ports(served)
    assert served.web_url.startswith(f"http://127.0.0.1:{web_port}/?url=")
    assert served.url == f"rerun+http://127.0.0.1:{grpc_port}/proxy"


def test_close_and_garbage_collection_stop_the_viewer() -> None:
    stream = _serve(3)
    pid, ports = stream.viewer_pid, _ports(stream)
    assert pid is not None and not _gone(pid)
    stream.close()
    assert _gone(pid)
    assert all(not _listening_addresses(port) for port in ports)
    stream.close()  # idempotent
    forgotten = _serve(3)
    pid = forgotten.viewer_pid
    assert pid is not None and not _gone(pid)
    del forgotten
    gc.collect()
    deadline = time.monotonic() + 10.0
    while not _gone(pid):
        assert time.monotonic() < deadline, "the viewer outlived its stream"
        time.sleep(0.05)


def _blade_pixels(png: bytes) -> np.ndarray:
    """Mask of the pixels of the blade's colour in the 3-D view (left 60 %, below the top
    bar, where the viewer puts it: the blueprint's column shares 3:2)."""
    rgb = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int32)
    h, w, _ = rgb.shape
    view = rgb[40 : h - 200, : int(0.6 * w)]
    target = np.array(BLADE_COLOR)
    return np.all(np.abs(view - target) <= np.array([40, 40, 60]), axis=-1)


@pytest.mark.slow
def test_browser_renders_the_blade(served: RerunStream, tmp_path: Path) -> None:
    if not CHROMIUM.exists():
        pytest.skip(f"{CHROMIUM} is missing: `make test` installs Debian's chromium as root")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(tmp_path / "profile"),  # a fresh profile
            executable_path=str(CHROMIUM),
            headless=True,
            args=CHROMIUM_FLAGS,
            viewport=VIEWPORT,  # type: ignore[arg-type]
        )
        try:
            page = context.new_page()
            page.goto(served.web_url, wait_until="load")
            loading = page.screenshot(path=str(tmp_path / "loading.png"))
            assert _blade_pixels(loading).sum() == 0  # the loading screen has no blade
            deadline = time.monotonic() + RENDER_TIMEOUT_S
            while True:
                shot = page.screenshot(path=str(tmp_path / "viewer.png"))
                blade = _blade_pixels(shot)
                if blade.sum() > 300:
                    break
                assert time.monotonic() < deadline, (
                    f"no blade after {RENDER_TIMEOUT_S} s; see {tmp_path / 'viewer.png'}"
                )
                time.sleep(0.5)
        finally:
            context.close()
    rows, cols = np.nonzero(blade)
    extent = (int(np.ptp(rows)), int(np.ptp(cols)))
    assert max(extent) > 80, extent  # a line from the hub to the tip, not a dot or a label
    before = np.asarray(Image.open(io.BytesIO(loading)).convert("L"), dtype=np.int32)
    after = np.asarray(Image.open(io.BytesIO(shot)).convert("L"), dtype=np.int32)
    assert np.mean(np.abs(after - before) > 16) > 0.05  # the page changed from the loading one
