#!/usr/bin/python3
"""eddy-web in a real browser: headless Chromium driven by Selenium.

Each case starts its own eddyd and eddy-web on 127.0.0.1 (port 0, the bound
ports read from their logs) and a headless Chromium whose WebGL2 runs on
SwiftShader (--use-angle=swiftshader --enable-unsafe-swiftshader; plain
--use-gl=swiftshader gives no WebGL2 with Chromium 120+), and kills all of
them at the end. Every wait is bounded; rates are compared against an in-run
control, never against an absolute threshold.

  browser_test.py --eddyd PATH --eddy PATH --eddy-web PATH CASE [--save-screenshot FILE]

CASE: index | page | pause | stalled | reconnect | screenshot. Exit 0 = passed, 77 = skipped
(no Selenium or Chromium here), anything else = failed.
Needs Debian's python3-selenium, chromium and chromium-driver, hence
/usr/bin/python3 (another python3 first on PATH may not see Debian modules).
"""

import argparse
import json
import os
import queue
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.error
import urllib.parse
import urllib.request

SKIP = 77
CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"


class Failure(Exception):
    pass


def check(condition, message):
    if not condition:
        raise Failure(message)


def wait_for(condition, timeout, what):
    """Polls condition() every 50 ms until it is truthy; fails after timeout s."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise Failure("timed out after %.0f s waiting for %s" % (timeout, what))
        time.sleep(0.05)


class Process:
    """A child whose stderr is read line by line on a thread."""

    def __init__(self, argv):
        self.argv = argv
        self.lines = queue.Queue()
        self.log = []
        self.proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     text=True)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stderr:
            self.log.append(line)
            self.lines.put(line)

    def wait_line(self, pattern, timeout=30):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.1)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            m = re.search(pattern, line)
            if m:
                return m
        raise Failure("%s did not log /%s/; log:\n%s" % (self.argv[0], pattern, "".join(self.log)))

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)


class Stack:
    """eddyd + eddy-web + a headless Chromium, torn down in reverse."""

    def __init__(self, args, download_dir=None, state_dir=None):
        self.args = args
        self.children = []
        self.driver = None
        self.state_dir = state_dir
        self.eddyd = self.start_eddyd("127.0.0.1:0")
        port = self.eddyd.wait_line(r"listening on .*\(port (\d+)\)").group(1)
        self.eddyd_address = "127.0.0.1:" + port
        web = self._start([args.eddy_web, "--listen=127.0.0.1:0", "--server=" + self.eddyd_address])
        self.web = "http://" + web.wait_line(r"eddy-web listening on (127\.0\.0\.1:\d+)").group(1)
        self.web_port = int(self.web.rsplit(":", 1)[1])
        self.driver = make_driver(download_dir)

    def start_eddyd(self, listen):
        argv = [self.args.eddyd, "--listen=" + listen, "--threads=1"]
        if self.state_dir:
            argv.append("--state_dir=" + self.state_dir)
        return self._start(argv)

    def _start(self, argv):
        p = Process(argv)
        self.children.append(p)
        return p

    def close(self):
        if self.driver is not None:
            try:
                self.driver.quit()
            except Exception:  # the browser may already be gone
                pass
        for child in reversed(self.children):
            child.stop()

    def post(self, path, **params):
        data = urllib.parse.urlencode(params).encode()
        with urllib.request.urlopen(self.web + path, data=data, timeout=10) as r:
            return json.load(r)

    def get(self, path):
        with urllib.request.urlopen(self.web + path, timeout=10) as r:
            return json.load(r)

    def create_session(self, **params):
        return self.post("/api/sessions", **params)["id"]

    def eddy(self, *argv):
        out = subprocess.run([self.args.eddy, "--server", self.eddyd_address] + list(argv),
                             capture_output=True, text=True, timeout=30)
        check(out.returncode == 0, "eddy %s failed: %s" % (" ".join(argv), out.stderr))
        return out.stdout

    def open_viewer(self, session_id):
        self.driver.get(self.web + "/sessions/" + urllib.parse.quote(session_id, safe=""))
        wait_for(lambda: self.stats() and self.stats()["frames"] >= 3, 60, "the first frames")

    def stats(self):
        return self.driver.execute_script("return window.eddyStats || null")


def make_driver(download_dir):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in ["--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                 "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--window-size=1200,800", "--force-device-scale-factor=1"]:
        options.add_argument(flag)
    if download_dir:
        options.add_experimental_option("prefs", {"download.default_directory": download_dir,
                                                  "download.prompt_for_download": False})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


# A 64x64 grey-level sample of the WebGL canvas (preserveDrawingBuffer keeps
# it readable), taken in the page since Debian's python3 has no PIL.
SAMPLE_JS = """
const src = document.getElementById('view');
const c = document.createElement('canvas');
c.width = 64; c.height = 64;
const g = c.getContext('2d');
g.drawImage(src, 0, 0, 64, 64);
const d = g.getImageData(0, 0, 64, 64).data;
const out = [];
for (let i = 0; i < d.length; i += 4) out.push(d[i] + d[i + 1] + d[i + 2]);
return out;
"""


def frame_rate(stack, seconds):
    """Frames the page received per second over `seconds` of wall time."""
    start, t0 = stack.stats()["frames"], time.monotonic()
    time.sleep(seconds)
    return (stack.stats()["frames"] - start) / (time.monotonic() - t0)


def lit_pixels(sample):
    background = min(sample)
    return sum(1 for v in sample if v > background + 60)


def changed_pixels(a, b):
    return sum(1 for x, y in zip(a, b) if abs(x - y) > 30)


def sample_until(stack, good, what):
    """Samples the canvas until good(sample) holds (30 s at most)."""
    def attempt():
        sample = stack.driver.execute_script(SAMPLE_JS)
        return sample if good(sample) else None
    return wait_for(attempt, 30, what)


def case_page(stack):
    session = stack.create_session(particles=20000, obstacle="sphere")
    stack.open_viewer(session)
    # Frames can arrive before an animation frame draws them (SwiftShader
    # draws a few times a second here), so wait for the pixels themselves.
    first = sample_until(stack, lambda s: lit_pixels(s) > 40, "particles on the canvas")
    frames_before = stack.stats()["frames"]
    second = sample_until(stack, lambda s: changed_pixels(first, s) > 20, "the picture to change")
    lit, changed = lit_pixels(first), changed_pixels(first, second)
    # The frame that changed the picture may have been counted before
    # frames_before was read, and a session behind its pace (a slow machine,
    # a sanitizer build) publishes at a fraction of its viewers' rate
    # (Session.publish_backoff): wait for the next frame rather than
    # expecting it already.
    stats = wait_for(lambda: (lambda s: s if s["frames"] > frames_before else None)(stack.stats()),
                     30, "the frame counter to rise above %d" % frames_before)
    check(stats["shown"] == 20000 and stats["total"] == 20000, "particle counts: %s" % stats)
    overlay = stack.driver.find_element("id", "overlay").text
    check("frames/s" in overlay and "20000 / 20000" in overlay, "overlay: %r" % overlay)
    print("page: %d sampled pixels lit, %d changed, %d frames, %d fps" %
          (lit, changed, stats["frames"], stats["fps"]))
    # The overlay's density CV is the frame's: every particle at one point
    # fills one of the 4096 cells, CV = sqrt(4095) = 63.9922 at every step.
    point = stack.eddy("session", "create", "--particles", "500", "--emitter", "sphere",
                       "--emitter-radius", "0").strip()
    stack.open_viewer(point)
    overlay = wait_for(lambda: (lambda t: t if "density CV 63.9922" in t else None)(
        stack.driver.find_element("id", "overlay").text), 30, "the overlay's density CV")
    check(abs(stack.stats()["densityCv"] - 4095 ** 0.5) < 1e-9, "stats: %s" % stack.stats())


def case_index(stack):
    """The session list shows a session; the form creates one and opens it;
    the viewer of an unknown session says NOT_FOUND."""
    listed = stack.create_session(particles=1000)
    stack.driver.get(stack.web + "/")
    rows = wait_for(lambda: stack.driver.find_elements("css selector", "#sessions tbody tr"), 30,
                    "the session list")
    cells = [c.text for c in rows[0].find_elements("tag name", "td")]
    check(cells[0] == listed and cells[1] == "running" and cells[3] == "1000",
          "list row: %s" % cells)
    form = stack.driver.find_element("id", "create")
    particles = form.find_element("name", "particles")
    particles.clear()
    particles.send_keys("3000")
    form.find_element("name", "dimension").send_keys("2")
    stack.driver.find_element("id", "create-button").click()
    wait_for(lambda: "/sessions/" in stack.driver.current_url, 30, "the viewer to open")
    wait_for(lambda: stack.stats() and stack.stats()["frames"] >= 3, 60, "the new session's frames")
    created = urllib.parse.unquote(stack.driver.current_url.split("/sessions/", 1)[1])
    check(created != listed, "the form opened the old session")
    out = stack.eddy("session", "get", created)
    check("3000 advection" in out and "2D" in out, "the created session: %s" % out)
    # An unknown id: the viewer says what eddyd said, and keeps retrying.
    stack.driver.get(stack.web + "/sessions/s-000000000000")
    status = wait_for(lambda: stack.driver.find_element("id", "status").text, 30,
                      "the viewer of an unknown session to say why")
    check("NOT_FOUND" in status and "s-000000000000" in status, "status: %r" % status)
    print("index: listed %s, created %s (2D, 3000 particles) from the form; unknown id: %r" %
          (listed, created, status))


def case_pause(stack):
    session = stack.create_session(particles=2000)
    stack.open_viewer(session)
    check("running" in stack.eddy("session", "get", session), "the session should run first")
    stack.driver.find_element("id", "pause").click()
    wait_for(lambda: "state       paused" in stack.eddy("session", "get", session), 20,
             "eddy session get to say paused")
    step = stack.get("/api/session?id=" + urllib.parse.quote(session))["step"]
    time.sleep(0.5)
    check(stack.get("/api/session?id=" + urllib.parse.quote(session))["step"] == step,
          "the session kept stepping while paused")
    wait_for(lambda: stack.driver.find_element("id", "pause").text == "resume", 10,
             "the button to read resume")
    stack.driver.find_element("id", "step").click()
    wait_for(lambda: int(stack.get("/api/session?id=" + urllib.parse.quote(session))["step"]) ==
             int(step) + 1, 10, "the step button to take one step")
    stack.driver.find_element("id", "pause").click()
    wait_for(lambda: "state       running" in stack.eddy("session", "get", session), 20,
             "eddy session get to say running again")
    print("pause: paused at step %s, stepped once, resumed" % step)


def stall_socket(port, session):
    """A WebSocket client that does the handshake and then never reads."""
    s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)  # fill up quickly
    s.settimeout(10)
    s.connect(("127.0.0.1", port))
    # The browser's default stream options, so the stalled peer shares its
    # upstream call.
    target = "/ws?" + urllib.parse.urlencode({"id": session, "rate": "30",
                                              "max_particles": "100000",
                                              "encoding": "quantized16"})
    s.sendall(("GET %s HTTP/1.1\r\nHost: 127.0.0.1:%d\r\nUpgrade: websocket\r\n"
               "Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n"
               "Sec-WebSocket-Version: 13\r\n\r\n" % (target, port)).encode())
    response = b""
    while b"\r\n\r\n" not in response:
        chunk = s.recv(1)
        check(chunk, "the gateway closed the stalled socket during the handshake")
        response += chunk
    check(response.startswith(b"HTTP/1.1 101"), "handshake: %r" % response[:80])
    return s


def case_stalled(stack):
    """The browser's frame rate beside a stalled peer against its rate alone,
    in alternating windows (alone, beside, alone, ...; a fresh stalled
    socket for each beside window), so that load from elsewhere on the
    machine, or eddyd publishing less while behind its pace, shifts both
    alike: the medians are compared."""
    session = stack.create_session(particles=20000)
    stack.open_viewer(session)
    time.sleep(1)  # past the first frames' warm-up
    alone, beside = [], []
    for _ in range(3):
        alone.append(frame_rate(stack, 2.5))
        skipped = stack.get("/api/stats")["frames_skipped"]
        stalled = stall_socket(stack.web_port, session)
        try:
            wait_for(lambda: stack.get("/api/stats")["frames_skipped"] > skipped, 60,
                     "the stalled socket to start skipping")
            beside.append(frame_rate(stack, 2.5))
            gateway = stack.get("/api/stats")
        finally:
            stalled.close()
        check(gateway["upstreams"] == 1, "the stalled peer should share the browser's stream")
    median = lambda v: sorted(v)[len(v) // 2]
    print("stalled: browser frames/s alone %s, beside a stalled peer %s; gateway %s" %
          (["%.1f" % r for r in alone], ["%.1f" % r for r in beside], gateway))
    check(median(alone) > 0, "no frames in the control windows")
    check(median(beside) > 0.6 * median(alone),
          "the stalled peer slowed the browser: median %.1f vs %.1f frames/s" %
          (median(beside), median(alone)))


def case_reconnect(stack):
    """eddyd goes away: the page says so and retries; eddyd comes back on
    the same port and state directory: the page streams the restored
    session again by itself."""
    session = stack.create_session(particles=2000)
    stack.open_viewer(session)
    stack.eddyd.stop()  # SIGTERM: streams end UNAVAILABLE, a final checkpoint
    wait_for(lambda: stack.stats()["link"] != "streaming", 30, "the page to notice")
    status = wait_for(lambda: stack.driver.find_element("id", "status").text, 30,
                      "the page to show why")
    check("reconnecting" in status, "status: %r" % status)
    down_at, frames = time.monotonic(), stack.stats()["frames"]
    time.sleep(2)  # a few failed attempts (backoff grows)
    check(stack.stats()["frames"] == frames, "frames arrived with eddyd down")
    stack.eddyd = stack.start_eddyd(stack.eddyd_address)
    stack.eddyd.wait_line(r"listening on", 30)
    wait_for(lambda: stack.stats()["frames"] > frames + 3 and stack.stats()["link"] == "streaming",
             60, "the page to stream again after eddyd came back")
    print("reconnect: the page said %r; streaming again %.1f s after eddyd went down" %
          (status, time.monotonic() - down_at))


def case_screenshot(stack, download_dir, save):
    session = stack.create_session(particles=12000, obstacle="sphere", seed=7)
    stack.open_viewer(session)
    time.sleep(2)  # trails fill in
    stack.driver.find_element("id", "screenshot").click()
    png = wait_for(lambda: [f for f in os.listdir(download_dir) if f.endswith(".png")], 30,
                   "the screenshot download")
    with open(os.path.join(download_dir, png[0]), "rb") as f:
        data = f.read()
    check(data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10000,
          "the screenshot is not a PNG of a picture (%d bytes)" % len(data))
    print("screenshot: %s, %d bytes" % (png[0], len(data)))
    if save:
        stack.driver.save_screenshot(save)  # the whole page, overlay and controls
        print("saved the page to", save)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--eddyd", required=True)
    parser.add_argument("--eddy", required=True)
    parser.add_argument("--eddy-web", required=True)
    parser.add_argument("--save-screenshot", default="")
    parser.add_argument("case", choices=["index", "page", "pause", "stalled", "reconnect",
                                         "screenshot"])
    args = parser.parse_args()
    try:
        import selenium  # noqa: F401
    except ImportError:
        print("SKIP: no selenium module (apt-get install python3-selenium)")
        return SKIP
    if not (os.path.exists(CHROMIUM) and os.path.exists(CHROMEDRIVER)):
        print("SKIP: no %s or %s (apt-get install chromium chromium-driver)" %
              (CHROMIUM, CHROMEDRIVER))
        return SKIP

    download_dir = tempfile.mkdtemp(prefix="eddy-web-download-")
    stack = None
    try:
        stack = Stack(args, download_dir if args.case == "screenshot" else None,
                      tempfile.mkdtemp(prefix="eddy-web-state-", dir=download_dir)
                      if args.case == "reconnect" else None)
        if args.case == "index":
            case_index(stack)
        elif args.case == "page":
            case_page(stack)
        elif args.case == "pause":
            case_pause(stack)
        elif args.case == "stalled":
            case_stalled(stack)
        elif args.case == "reconnect":
            case_reconnect(stack)
        else:
            case_screenshot(stack, download_dir, args.save_screenshot)
        return 0
    except Failure as e:
        print("FAILED:", e)
        if stack is not None:
            for child in stack.children:
                sys.stdout.write("".join(child.log[-20:]))
        return 1
    finally:
        if stack is not None:
            stack.close()
        shutil.rmtree(download_dir, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
