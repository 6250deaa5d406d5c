#!/usr/bin/env python3
"""Renders a study's report.html in headless Chromium (through chromedriver's W3C HTTP API,
standard library only) at 1280 and 800 px; fails on console errors, horizontal overflow, or a
key-numbers table below the first screen; saves a screenshot per width.

usage: check_report.py REPORT_HTML SCREENSHOT_DIR
"""

import base64
import json
import os
import socket
import subprocess
import sys
import time
import urllib.request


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


def main():
    report, shots = os.path.abspath(sys.argv[1]), sys.argv[2]
    os.makedirs(shots, exist_ok=True)
    port = free_port()
    driver = subprocess.Popen(["chromedriver", f"--port={port}"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    failures = []
    try:
        for _ in range(100):
            try:
                call(port, "GET", "/status")
                break
            except OSError:
                time.sleep(0.1)
        for width, height in [(1280, 900), (800, 900)]:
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
                                f"--window-size={width},{height}",
                            ],
                        },
                        "goog:loggingPrefs": {"browser": "ALL"},
                    }
                }
            }
            sid = call(port, "POST", "/session", caps)["sessionId"]
            try:
                call(port, "POST", f"/session/{sid}/url", {"url": "file://" + report})
                sizes = call(
                    port,
                    "POST",
                    f"/session/{sid}/execute/sync",
                    {
                        "script": "const k = document.querySelector('table.key');"
                        "return [document.documentElement.scrollWidth, document.documentElement.clientWidth,"
                        " k ? k.getBoundingClientRect().bottom : -1, window.innerHeight,"
                        " document.documentElement.scrollHeight];",
                        "args": [],
                    },
                )
                scroll, client, key_bottom, inner, page = sizes
                print(f"{width} px: page {scroll}×{page} px, viewport {client}×{inner}, key numbers end at {key_bottom:.0f} px")
                if scroll > client:
                    failures.append(f"{width} px: horizontal overflow ({scroll} px wide for {client})")
                if not 0 < key_bottom <= inner:
                    failures.append(f"{width} px: the key-numbers table is not within the first screen ({key_bottom})")
                logs = call(port, "POST", f"/session/{sid}/se/log", {"type": "browser"})
                for entry in logs:
                    if entry.get("level") == "SEVERE":
                        failures.append(f"{width} px: console error: {entry.get('message')}")
                png = base64.b64decode(call(port, "GET", f"/session/{sid}/screenshot"))
                path = os.path.join(shots, f"report-{width}.png")
                with open(path, "wb") as f:
                    f.write(png)
                print(f"  screenshot {path}")
            finally:
                call(port, "DELETE", f"/session/{sid}")
    finally:
        driver.terminate()
    for f in failures:
        print("FAIL:", f, file=sys.stderr)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
