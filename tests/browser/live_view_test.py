#!/usr/bin/env python3
"""The live view in a real browser (issue: watch and steer a run from the browser).

Runs a paced simulated run with `ipamacs run --realtime --serve 127.0.0.1:0 --json`, opens
the printed address in headless Chromium (tests/browser/cdp.py) and checks, as an operator
would see it: the page connects and shows the run as running, the scopes redraw with newer
rows, the panel names the pattern; a real mouse click on Stop ends the run with SIGINT's
safe stop (exit status 130), the page shows it stopped, and the log is complete (one row per
period run, 9 columns each). Screenshots of the running and the stopped page are written
to --out for a person to look at.

  live_view_test.py --ipamacs build/release/app/ipamacs --data data --out build/release/browser
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import cdp  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ipamacs", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    log = os.path.join(a.out, "live_view_run.tsv")
    result = os.path.join(a.out, "live_view_run.json")
    for f in (log, result):
        if os.path.exists(f):
            os.remove(f)
    # The published wedge run with its hold made 120 s long, so a slow browser start on a busy
    # machine still finds the run running when it clicks Stop.
    pattern = os.path.join(a.out, "wedge_long_hold.txt")
    with open(os.path.join(a.data, "patterns/wedge_force_feedback.txt")) as f:
        text = f.read().replace("dt=7000:", "dt=120000:", 1)
    assert "dt=120000:" in text
    with open(pattern, "w") as f:
        f.write(text)
    run = subprocess.Popen(
        [a.ipamacs, "run", pattern,
         "--rig", os.path.join(a.data, "rig/wedge.toml"), "--freq", "200", "--realtime",
         "--serve", "127.0.0.1:0", "--log", log, "--json", result],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = None
    deadline = time.time() + 60
    while time.time() < deadline and url is None:
        line = run.stdout.readline()
        if not line:
            break
        m = re.search(r"live view: (http://\S+)", line)
        if m:
            url = m.group(1)
    assert url, "ipamacs run did not print the live view's address"
    print("page:", url)
    browser = cdp.Browser()
    try:
        browser.navigate(url)
        browser.wait_for("window.ipamacsStats && window.ipamacsStats.state === 'running' && "
                         "window.ipamacsStats.rows > 20", 60, "the page to show the run running")
        browser.wait_for("document.querySelectorAll('.scope canvas').length >= 3", 30,
                         "three scopes drawn")
        first = browser.wait_for("window.ipamacsStats.drawn_t", 30, "a first redraw")
        later = browser.wait_for(f"window.ipamacsStats.drawn_t > {first} + 0.5 && "
                                 "window.ipamacsStats.drawn_t", 30, "the scopes to move on")
        print(f"scopes redrawn: newest row at {first:.2f} s, then {later:.2f} s")
        pattern = browser.eval("document.getElementById('p-pattern').textContent")
        assert re.fullmatch(r"\d+ of 4", pattern), f"panel pattern: {pattern!r}"
        assert browser.eval("document.getElementById('stop').disabled") is False
        browser.screenshot(os.path.join(a.out, "live_view.png"))
        browser.click("#stop")
        browser.wait_for("window.ipamacsStats.stop_response === 200", 30, "POST /api/stop")
        try:
            status = run.wait(60)
        except subprocess.TimeoutExpired:
            run.kill()
            raise AssertionError("the run did not end after Stop")
        out, err = run.communicate()
        print(out.strip().splitlines()[-1] if out.strip() else "")
        assert status == 130, f"exit status {status}, expected 130 (SIGINT's safe stop)\n{err}"
        assert "stop requested from the live view" in err, err
        ended = browser.wait_for("window.ipamacsStats.ended", 30, "the page to show the end")
        assert ended["exit_status"] == 130 and not ended["completed"], ended
        state = browser.eval("document.getElementById('state').textContent")
        assert state == "stopped", f"page state {state!r}"
        browser.screenshot(os.path.join(a.out, "live_view_stopped.png"))
        stats = browser.eval("JSON.stringify(window.ipamacsStats.latencies_ms.length)")
        print("latency samples in the page:", stats)
    finally:
        browser.close()
        if run.poll() is None:
            run.kill()
    # The log is complete: one 9-column row per period, n·T in column 1.
    with open(result) as f:
        doc = json.load(f)
    assert doc["outcome"]["exit_status"] == 130, doc["outcome"]
    rows = [line.split("\t") for line in open(log) if line.strip() and line[0] != "#"]
    assert len(rows) == doc["periods"] == doc["log_rows"], (len(rows), doc["periods"])
    assert all(len(r) == 9 for r in rows)
    T = 1.0 / doc["frequency_hz"]
    assert abs(float(rows[-1][0]) - (len(rows) - 1) * T) < 1e-9, rows[-1][0]
    print(f"log complete: {len(rows)} rows up to {float(rows[-1][0]):.3f} s; "
          f"screenshots in {a.out}")
    view_finished(a, log, result)
    print("OK")


def view_finished(a, log, result):
    """`ipamacs view` on a folder with the run's log, its JSON and a fit's plot data: the log
    as the three scopes, the plot data as measured vs model with a residual panel."""
    folder = os.path.join(a.out, "view")
    os.makedirs(folder, exist_ok=True)
    for src in (log, result):
        with open(src) as f, open(os.path.join(folder, os.path.basename(src)), "w") as g:
            g.write(f.read())
    with open(os.path.join(folder, "fit.png.1.tsv"), "w") as f:
        f.write("# ipamacs: test\n# time_s\tmeasured_mm\tfitted_mm\tresidual_counts\n")
        for k in range(50):
            f.write(f"{k * 0.01}\t{k * 0.1}\t{k * 0.1 + 0.001}\t{(-1) ** k}\n")
    view = subprocess.Popen([a.ipamacs, "view", folder, "--serve", "127.0.0.1:0", "--for", "120"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    browser = None
    try:
        line = view.stdout.readline()
        m = re.search(r"view: (http://\S+)", line)
        assert m, f"ipamacs view printed {line!r}"
        browser = cdp.Browser()
        browser.navigate(m.group(1))
        names = browser.wait_for("[...document.querySelectorAll('#files li')].map(l => l.dataset.name)"
                                 ".join(',')", 30, "the file list")
        assert names == "fit.png.1.tsv,live_view_run.json,live_view_run.tsv", names
        browser.click("#files li[data-name='live_view_run.tsv']")
        browser.wait_for("document.querySelectorAll('.scope canvas').length >= 3 && "
                         "document.querySelectorAll('.scope h3')[0].textContent.startsWith('Positions')",
                         30, "the log's three scopes")
        browser.click("#files li[data-name='fit.png.1.tsv']")
        titles = browser.wait_for("(() => { const t = [...document.querySelectorAll('.scope h3')]"
                                  ".map(h => h.textContent); return t.length === 2 ? t.join('|') : null; })()",
                                  30, "measured vs model and the residual panel")
        assert titles == "fit.png.1.tsv|residual", titles
        meta = browser.eval("document.getElementById('meta').textContent")
        assert "ipamacs" in meta and "test" in meta, meta
        browser.click("#files li[data-name='live_view_run.json']")
        browser.wait_for("document.getElementById('body').textContent.includes('ipamacs.run')", 30,
                         "the JSON result as a table")
        browser.screenshot(os.path.join(a.out, "view.png"))
        print("view: the log's scopes, measured vs model with its residual panel, the JSON table")
    finally:
        if browser:
            browser.close()
        view.terminate()
        assert view.wait(30) == 0, "ipamacs view did not end with status 0 on SIGTERM"


if __name__ == "__main__":
    main()
