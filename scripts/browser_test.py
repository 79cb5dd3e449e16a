#!/usr/bin/env python3
"""Renders shocklog report pages in headless Chromium and checks them as a browser sees
them, at 1400 and at 800 px wide: every <img> loaded and decoded (complete,
naturalWidth > 0), every <section> with a heading and content, no sideways scrolling
(document.documentElement.scrollWidth <= innerWidth), no resource failed, no request
left the machine (file: and data: only), no console error or exception, no script
element and no dialog. Then as printed (print media emulated): no navigation, every
figure kept on one page (break-inside: avoid), every folded part's content laid out,
and a PDF rendered. Saves screenshots of each page next to it (PAGE-wide.png and
PAGE-narrow.png at 1400 and 800 px, PAGE-phone.png at 390 px, and their first screens
PAGE-*-top.png) and the print as PAGE-print.pdf; none committed.

Usage: scripts/browser_test.py [--chromium PATH] PAGE.html...
Standard library only: the Chrome DevTools Protocol over --remote-debugging-pipe
(the browser reads NUL-terminated JSON on fd 3 and writes on fd 4).
"""

import argparse
import base64
import json
import select
import os
import shutil
import subprocess
import sys
import tempfile
import time


class Browser:
    def __init__(self, chromium):
        self.profile = tempfile.mkdtemp(prefix="shocklog-chromium-")
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()

        # The pipe ends become fds 3 and 4 in the child (dup2 clears close-on-exec);
        # close_fds=False because Popen would close them again after preexec_fn.
        # Copies first: a pipe end may already be fd 3 or 4, and dup2 onto itself
        # would leave it close-on-exec.
        def wire():
            read_end, write_end = os.dup(to_child_r), os.dup(from_child_w)
            os.dup2(read_end, 3)
            os.dup2(write_end, 4)

        self.proc = subprocess.Popen(
            [
                chromium,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--disable-dev-shm-usage",
                "--no-first-run",
                "--no-default-browser-check",
                "--remote-debugging-pipe",
                f"--user-data-dir={self.profile}",
                "about:blank",
            ],
            close_fds=False,
            preexec_fn=wire,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self.buffer = b""
        self.next_id = 0
        self.events = []

    def send(self, method, params=None, session=None):
        self.next_id += 1
        message = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self.to_child, json.dumps(message).encode() + b"\0")
        want = self.next_id
        while True:
            reply = self.read(deadline=time.time() + 30)
            if reply.get("id") == want:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})

    def read(self, deadline):
        while b"\0" not in self.buffer:
            remaining = deadline - time.time()
            if remaining <= 0 or not select.select([self.from_child], [], [], remaining)[0]:
                raise TimeoutError("no answer from chromium")
            chunk = os.read(self.from_child, 1 << 16)
            if not chunk:
                raise RuntimeError("chromium closed the pipe")
            self.buffer += chunk
        raw, self.buffer = self.buffer.split(b"\0", 1)
        message = json.loads(raw)
        if "method" in message:
            self.events.append(message)
        return message

    def wait_event(self, method, timeout=30):
        deadline = time.time() + timeout
        while True:
            for event in self.events:
                if event["method"] == method:
                    self.events.remove(event)
                    return event
            self.read(deadline)

    def close(self):
        try:
            os.write(self.to_child, json.dumps({"id": 0, "method": "Browser.close"}).encode() + b"\0")
            self.proc.wait(timeout=10)
        except Exception:
            self.proc.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


PAGE_CHECK = """JSON.stringify({
  images: Array.from(document.images).map(i => ({src: i.getAttribute('src'),
      ok: i.complete && i.naturalWidth > 0, width: i.naturalWidth})),
  scripts: document.scripts.length,
  title: document.title,
  verdict: !!document.getElementById('verdict'),
  // Each section's content beyond its heading: text or an image, as rendered.
  sections: Array.from(document.querySelectorAll('section')).map(s => {
    const heading = s.querySelector('h2');
    const text = s.innerText.length - (heading ? heading.innerText.length : 0);
    return {id: s.id || '(no id)', heading: !!heading, text: text,
            images: s.querySelectorAll('img').length};
  }),
  scrollWidth: document.documentElement.scrollWidth,
  innerWidth: window.innerWidth,
  // What sticks out past the right edge, for the message (the first few).
  wide: Array.from(document.querySelectorAll('main *'))
      .filter(e => e.getBoundingClientRect().right > window.innerWidth + 1)
      .filter(e => !(e.parentElement && e.parentElement.closest('.table, table, pre')))
      .slice(0, 5).map(e => e.tagName.toLowerCase() + (e.className ? '.' + e.className : '')
                          + ' ' + Math.round(e.getBoundingClientRect().right) + ' px')
})"""

PRINT_CHECK = """JSON.stringify({
  nav: Array.from(document.querySelectorAll('nav')).map(n => getComputedStyle(n).display),
  figures: Array.from(document.querySelectorAll('figure')).map(f => getComputedStyle(f).breakInside),
  // Every folded part's content laid out on paper (a closed <details> shows only its
  // summary on screen).
  folded: Array.from(document.querySelectorAll('details')).map(d => ({
    summary: (d.querySelector('summary') || {}).innerText,
    height: Array.from(d.children).filter(c => c.tagName !== 'SUMMARY')
        .reduce((h, c) => h + c.getBoundingClientRect().height, 0)
  }))
})"""

# Widths the page is checked at: a laptop's and a narrow window (half a laptop screen,
# a tablet); the page may not scroll sideways at either. A phone's (390 px) is only
# looked at, in its screenshot.
WIDTHS = {"wide": 1400, "narrow": 800}


def evaluate(browser, session, expression):
    result = browser.send("Runtime.evaluate", {"expression": expression, "returnByValue": True}, session)
    return json.loads(result["result"]["value"])


def check_width(browser, session, name, width):
    browser.send("Emulation.setDeviceMetricsOverride",
                 {"width": width, "height": 900, "deviceScaleFactor": 1, "mobile": False}, session)
    state = evaluate(browser, session, PAGE_CHECK)
    problems = []
    for image in state["images"]:
        if not image["ok"]:
            problems.append(f"{width} px: image `{image['src']}` did not load or decode")
    if not state["images"]:
        problems.append("the page has no images")
    for section in state["sections"]:
        if not section["heading"] or (section["text"] <= 0 and section["images"] == 0):
            problems.append(f"{width} px: section `{section['id']}` has no heading or no content")
    if state["scrollWidth"] > state["innerWidth"]:
        problems.append(f"{width} px: the page scrolls sideways ({state['scrollWidth']} px wide): "
                        + ", ".join(state["wide"]))
    browser.send("Emulation.clearDeviceMetricsOverride", session=session)
    return state, problems


def check_print(browser, session, pdf_path):
    browser.send("Emulation.setEmulatedMedia", {"media": "print"}, session)
    state = evaluate(browser, session, PRINT_CHECK)
    problems = []
    if any(display != "none" for display in state["nav"]):
        problems.append("print: the navigation is printed")
    if any(rule != "avoid" for rule in state["figures"]):
        problems.append("print: a figure may break across pages")
    for part in state["folded"]:
        if part["height"] <= 0:
            problems.append(f"print: folded part `{part['summary']}` prints empty")
    pdf = browser.send("Page.printToPDF", {"printBackground": False, "preferCSSPageSize": True}, session)
    data = base64.b64decode(pdf["data"])
    if not data.startswith(b"%PDF") or len(data) < 10_000:
        problems.append(f"print: no PDF rendered ({len(data)} bytes)")
    with open(pdf_path, "wb") as f:
        f.write(data)
    browser.send("Emulation.setEmulatedMedia", {"media": ""}, session)
    return state, problems


def screenshot(browser, session, width, path):
    browser.send("Emulation.setDeviceMetricsOverride",
                 {"width": width, "height": 900, "deviceScaleFactor": 1, "mobile": width < 600},
                 session)
    metrics = browser.send("Page.getLayoutMetrics", session=session)
    height = int(min(metrics["cssContentSize"]["height"], 16000))
    browser.send("Emulation.setDeviceMetricsOverride",
                 {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": width < 600},
                 session)
    shot = browser.send("Page.captureScreenshot", {"format": "png"}, session)
    with open(path, "wb") as f:
        f.write(base64.b64decode(shot["data"]))
    # The first screen alone, to look at without scaling a very long page down.
    clip = {"x": 0, "y": 0, "width": width, "height": min(height, 1400), "scale": 1}
    shot = browser.send("Page.captureScreenshot", {"format": "png", "clip": clip}, session)
    with open(path.replace(".png", "-top.png"), "wb") as f:
        f.write(base64.b64decode(shot["data"]))
    # Back to a laptop viewport for whatever comes next.
    browser.send("Emulation.clearDeviceMetricsOverride", session=session)


def check_page(browser, page):
    problems = []
    url = "file://" + os.path.abspath(page)
    target = browser.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    session = browser.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    for domain in ["Page", "Runtime", "Log", "Network"]:
        browser.send(f"{domain}.enable", session=session)
    browser.events.clear()
    browser.send("Page.navigate", {"url": url}, session)
    browser.wait_event("Page.loadEventFired")
    # Let late console messages and failures arrive.
    deadline = time.time() + 0.5
    try:
        while time.time() < deadline:
            browser.read(deadline)
    except TimeoutError:
        pass
    state = None
    for name, width in WIDTHS.items():
        state, found = check_width(browser, session, name, width)
        problems += found
    if state["scripts"]:
        problems.append(f"{state['scripts']} script element(s) on the page")
    if not state["verdict"]:
        problems.append("no verdict section")
    stem = os.path.splitext(page)[0]
    printed, found = check_print(browser, session, stem + "-print.pdf")
    problems += found
    state["printed_parts"] = len(printed["folded"])
    for event in browser.events:
        method, params = event["method"], event.get("params", {})
        if method == "Network.loadingFailed":
            problems.append(f"resource failed: {params.get('errorText')} (request {params.get('requestId')})")
        elif method == "Network.requestWillBeSent":
            request_url = params.get("request", {}).get("url", "")
            if not request_url.startswith(("file:", "data:", "about:")):
                problems.append(f"network request to `{request_url}`")
        elif method == "Runtime.exceptionThrown":
            problems.append(f"exception: {params.get('exceptionDetails', {}).get('text')}")
        elif method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            problems.append(f"console {params.get('type')}: {params.get('args')}")
        elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
            problems.append(f"log error: {params['entry'].get('text')} {params['entry'].get('url', '')}")
        elif method == "Page.javascriptDialogOpening":
            problems.append(f"a dialog opened: {params.get('message')}")
    for name, width in WIDTHS.items():
        screenshot(browser, session, width, f"{stem}-{name}.png")
    screenshot(browser, session, 390, stem + "-phone.png")
    browser.send("Target.closeTarget", {"targetId": target})
    return state, problems


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    parser.add_argument("pages", nargs="+")
    args = parser.parse_args()
    browser = Browser(args.chromium)
    failed = 0
    try:
        for page in args.pages:
            state, problems = check_page(browser, page)
            images = len(state["images"])
            if problems:
                failed += 1
                print(f"FAIL {page}: {images} images")
                for p in problems:
                    print(f"  - {p}")
            else:
                sections = len(state["sections"])
                print(f"ok   {page}: {images} images decoded and {sections} sections with content "
                      f"at {' and '.join(f'{w} px' for w in WIDTHS.values())}, no sideways scroll, "
                      f"no failed resource, no console error; printed with {state['printed_parts']} "
                      f"folded parts open; {os.path.splitext(page)[0]}-wide.png, -narrow.png, "
                      f"-phone.png, -print.pdf")
    finally:
        browser.close()
    print(f"{len(args.pages) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
