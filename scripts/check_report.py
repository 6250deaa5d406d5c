#!/usr/bin/env python3
"""Renders a study's report (report.html and every page its navigation links) in headless
Chromium, through chromedriver's W3C HTTP API (standard library only), at 1280 and 800 px,
and fails on what a reader would trip over:

- a console error, or a page wider than the window;
- the key-numbers table below the first screen, or a summary page taller than MAX_SCREENS
  screens at 1280 px (the detail pages may be longer: they are where the detail goes);
- a figure whose smallest text, at the width the page shows it in an 800 px window, is under
  MIN_TEXT_PX (the SVG's font sizes times the displayed / intrinsic width);
- in any figure, two equal tick labels on one axis, or a numbered categorical axis
  ("1 = first in the legend" instead of the names).

Prints every bound it enforces and what it measured; saves a screenshot of each page's first
screen at each width.

usage: check_report.py REPORT_HTML SCREENSHOT_DIR
"""

import base64
import collections
import json
import os
import re
import socket
import subprocess
import sys
import time
import urllib.request

MAX_SCREENS = 15
MIN_TEXT_PX = 11.0
WIDTHS = [(1280, 900), (800, 900)]


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def call(port, method, path, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(
        f"http://127.0.0.1:{port}{path}", data=data, method=method, headers={"Content-Type": "application/json"}
    )
    with urllib.request.urlopen(req, timeout=120) as r:
        return json.loads(r.read())["value"]


def svg_facts(path):
    """(intrinsic width, smallest font size, duplicate tick labels, numbered categorical axes)."""
    text = open(path, encoding="utf-8").read()
    width = float(re.search(r'<svg[^>]*\bwidth="([0-9.]+)"', text).group(1))
    sizes = [float(x) for x in re.findall(r'font-size="([0-9.]+)', text)]
    # Tick labels: an x axis's share one baseline and are centred, a y axis's share one right
    # edge; legend entries and titles are neither. Panels are stacked, so a y tick belongs to
    # the panel whose x axis is the first below it.
    x_ticks, y_ticks = collections.defaultdict(list), []
    for attrs, label in re.findall(r"<text([^>]*)>([^<]*)</text>", text):
        label = label.strip()
        x = re.search(r'\bx="([-0-9.]+)"', attrs)
        y = re.search(r'\by="([-0-9.]+)"', attrs)
        if not (label and x and y) or "rotate" in attrs:
            continue
        if 'dy="0.76em"' in attrs and 'text-anchor="middle"' in attrs:
            x_ticks[float(y.group(1))].append(label)
        elif 'text-anchor="end"' in attrs:
            y_ticks.append((float(x.group(1)), float(y.group(1)), label))
    axes = [v for v in x_ticks.values() if len(v) > 1]
    baselines = sorted(k for k, v in x_ticks.items() if len(v) > 1)
    by_panel = collections.defaultdict(list)
    for x, y, label in y_ticks:
        panel = next((k for k, b in enumerate(baselines) if b > y), len(baselines))
        by_panel[(x, panel)].append(label)
    axes += list(by_panel.values())
    duplicates = []
    for axis in axes:
        duplicates += [f"{label} ×{n}" for label, n in collections.Counter(axis).items() if n > 1]
    numbered = len(re.findall(r"1 = first in the legend", text))
    return width, min(sizes) if sizes else None, duplicates, numbered


def measure(port, sid, url):
    call(port, "POST", f"/session/{sid}/url", {"url": url})
    return call(
        port,
        "POST",
        f"/session/{sid}/execute/sync",
        {
            "script": "const k = document.querySelector('table.key');"
            "const imgs = [...document.querySelectorAll('figure img')].map(i => [i.getAttribute('src'), i.getBoundingClientRect().width]);"
            "const pages = [...document.querySelectorAll('nav.pages a')].map(a => a.getAttribute('href'));"
            "return {scroll: document.documentElement.scrollWidth, client: document.documentElement.clientWidth,"
            " key: k ? k.getBoundingClientRect().bottom : -1, inner: window.innerHeight,"
            " height: document.documentElement.scrollHeight, imgs: imgs, pages: pages};",
            "args": [],
        },
    )


def main():
    report, shots = os.path.abspath(sys.argv[1]), sys.argv[2]
    folder = os.path.dirname(report)
    os.makedirs(shots, exist_ok=True)
    print(
        f"bounds: summary page ≤ {MAX_SCREENS} screens at 1280×900; smallest figure text ≥ {MIN_TEXT_PX} px "
        "as shown at 800 px; 0 duplicate tick labels; 0 numbered categorical axes; no console error; no "
        "horizontal overflow; key numbers on the first screen"
    )
    port = free_port()
    driver = subprocess.Popen(["chromedriver", f"--port={port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    failures = []
    figures = {}
    try:
        for _ in range(100):
            try:
                call(port, "GET", "/status")
                break
            except OSError:
                time.sleep(0.1)
        for width, height in WIDTHS:
            caps = {
                "capabilities": {
                    "alwaysMatch": {
                        "browserName": "chrome",
                        "goog:chromeOptions": {
                            "binary": "/usr/bin/chromium",
                            "args": [
                                "--headless=new",
                                "--no-sandbox",
                                "--disable-gpu",
                                "--disable-dev-shm-usage",
                                "--hide-scrollbars",
                                f"--window-size={width},{height}",
                            ],
                        },
                        "goog:loggingPrefs": {"browser": "ALL"},
                    }
                }
            }
            sid = call(port, "POST", "/session", caps)["sessionId"]
            try:
                main_facts = measure(port, sid, "file://" + report)
                pages = ["report.html"] + [p for p in main_facts["pages"] if p != "report.html"]
                if len(pages) < 2:
                    failures.append(f"{width} px: the summary links no detail page")
                for page in pages:
                    facts = main_facts if page == "report.html" else measure(port, sid, "file://" + os.path.join(folder, page))
                    screens = facts["height"] / facts["inner"]
                    print(f"{width} px {page}: {facts['scroll']}×{facts['height']} px, {screens:.1f} screens, {len(facts['imgs'])} figures")
                    if facts["scroll"] > facts["client"]:
                        failures.append(f"{width} px {page}: horizontal overflow ({facts['scroll']} px wide for {facts['client']})")
                    if page == "report.html":
                        if not 0 < facts["key"] <= facts["inner"]:
                            failures.append(f"{width} px: the key-numbers table is not within the first screen ({facts['key']})")
                        if width == 1280 and screens > MAX_SCREENS:
                            failures.append(f"the summary page is {screens:.1f} screens at 1280 px (at most {MAX_SCREENS})")
                    if width == 800:
                        for src, shown in facts["imgs"]:
                            figures[src] = shown
                    for entry in call(port, "POST", f"/session/{sid}/se/log", {"type": "browser"}):
                        if entry.get("level") == "SEVERE":
                            failures.append(f"{width} px {page}: console error: {entry.get('message')}")
                    png = base64.b64decode(call(port, "GET", f"/session/{sid}/screenshot"))
                    with open(os.path.join(shots, f"{page[:-5]}-{width}.png"), "wb") as f:
                        f.write(png)
            finally:
                call(port, "DELETE", f"/session/{sid}")
    finally:
        driver.terminate()
    smallest, duplicates, numbered = None, 0, 0
    for src, shown in sorted(figures.items()):
        intrinsic, font, dups, num = svg_facts(os.path.join(folder, src))
        if font is None:
            failures.append(f"{src}: no text")
            continue
        on_screen = font * shown / intrinsic
        smallest = on_screen if smallest is None else min(smallest, on_screen)
        if on_screen < MIN_TEXT_PX:
            failures.append(f"{src}: smallest text {on_screen:.1f} px at 800 px (font {font} px, shown {shown:.0f} of {intrinsic:.0f} px)")
        if dups:
            failures.append(f"{src}: duplicate tick labels {dups}")
        duplicates += len(dups)
        if num:
            failures.append(f"{src}: a numbered categorical axis")
        numbered += num
    if not figures:
        failures.append("no figure found on any page")
    else:
        print(
            f"{len(figures)} figures: smallest text {smallest:.1f} px at 800 px, {duplicates} duplicate tick labels, "
            f"{numbered} numbered categorical axes; screenshots in {shots}"
        )
    for f in failures:
        print("FAIL:", f, file=sys.stderr)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
