#!/usr/bin/env python3
"""The live view's targets (docs/live_view.md#targets), measured and printed with a verdict:

  1. the control loop's timing is unchanged by connected browsers: wake-up lateness p99 of a
     1 kHz paced run with 3 browser clients vs none (the same script run), within 25 % or
     20 µs, whichever is larger;
  2. scope latency (a row's loop timestamp → its arrival in the page, measured in the
     browser) median ≤ 200 ms at 1 kHz; first paint ≤ 1 s as Chromium reports it;
  3. a 10-minute paced run with the clients grows the server's RSS by ≤ 5 MB.

Runs on the simulated reference rig, paced (`ipamacs run --realtime --freq 1000`):
  A. no --serve at all (for reference), --baseline-s long;
  B. --serve, no client, --baseline-s long;
  C. --serve, 3 headless Chromium browsers on the page, --minutes long (RSS sampled from 10 s in
     to the end).
  bench/live_view_bench.py --ipamacs build/release/app/ipamacs [--minutes 10] [--baseline-s 60]
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests", "browser"))
import cdp  # noqa: E402


def pattern_file(folder, seconds):
    path = os.path.join(folder, f"sine_{int(seconds)}s.txt")
    with open(path, "w") as f:
        f.write("# bench/live_view_bench.py: a slow sine on X, 10 s per pattern\n")
        left = seconds
        while left > 0:
            dt = min(10.0, left)
            f.write(f"dt={int(dt * 1000)}: fx(t)=0.2*sin(2*pi*0.5*t), fy(t)=0, fz(t)=0, "
                    "videoRate=0;\n")
            left -= dt
    return path


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def run(ipamacs, folder, name, seconds, serve, clients=0):
    log = os.path.join(folder, name + ".tsv")
    result = os.path.join(folder, name + ".json")
    cmd = [ipamacs, "run", pattern_file(folder, seconds), "--freq", "1000", "--realtime",
           "--log", log, "--json", result]
    if serve:
        cmd += ["--serve", "127.0.0.1:0"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    out = {"name": name}
    pages = []
    try:
        if serve:
            url = None
            while url is None:
                line = proc.stdout.readline()
                if not line:
                    raise RuntimeError(f"{name}: ipamacs run ended before printing its address")
                m = re.search(r"live view: (http://\S+)", line)
                url = m.group(1) if m else None
            if clients:
                # One browser each: a background tab would not paint (requestAnimationFrame
                # pauses there), and an operator's screen shows the page.
                pages = [cdp.Browser() for _ in range(clients)]
                for p in pages:
                    p.navigate(url)
                for p in pages:
                    p.wait_for("window.ipamacsStats && window.ipamacsStats.rows > 0", 60,
                               "rows in the page")
                paint = pages[0].eval("(performance.getEntriesByType('paint')"
                                      ".find(e => e.name === 'first-contentful-paint') || {}).startTime")
                out["first_paint_ms"] = paint
            time.sleep(min(10.0, seconds / 4))
            out["rss_start_kb"] = rss_kb(proc.pid)
            rss_end = out["rss_start_kb"]
            lat = []
            while proc.poll() is None:
                try:  # the peak while it runs (the process may end between poll and read)
                    rss_end = max(rss_end, rss_kb(proc.pid))
                except (FileNotFoundError, ProcessLookupError):
                    break
                if pages:
                    try:
                        for p in pages:
                            lat_p = p.eval("window.ipamacsStats.latencies_ms.splice(0)")
                            lat.extend(lat_p or [])
                    except Exception:
                        pass
                time.sleep(1.0)
            out["rss_end_kb"] = rss_end
            if pages:
                out["draws"] = [p.eval("window.ipamacsStats.draws || 0") for p in pages]
                out["latency_ms"] = lat
        proc.wait()
    finally:
        for p in pages:
            p.close()
        if proc.poll() is None:
            proc.kill()
    with open(result) as f:
        doc = json.load(f)
    out["p99_us"] = doc["timing"]["p99_us"]
    out["median_us"] = doc["timing"]["median_us"]
    out["missed"] = doc["timing"]["missed"]
    out["periods"] = doc["periods"]
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--ipamacs", required=True)
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--baseline-s", type=float, default=60.0)
    a = ap.parse_args()
    folder = tempfile.mkdtemp(prefix="ipamacs-live-bench-")
    print(f"live view bench: 1 kHz paced runs on the simulated reference rig ({folder})")
    A = run(a.ipamacs, folder, "no_serve", a.baseline_s, serve=False)
    print(f"  A no --serve:          p99 {A['p99_us']:.1f} µs, median {A['median_us']:.1f} µs, "
          f"{A['missed']} missed of {A['periods']}")
    B = run(a.ipamacs, folder, "serve_no_client", a.baseline_s, serve=True)
    print(f"  B --serve, no client:  p99 {B['p99_us']:.1f} µs, median {B['median_us']:.1f} µs, "
          f"{B['missed']} missed of {B['periods']}")
    C = run(a.ipamacs, folder, "serve_3_clients", a.minutes * 60, serve=True, clients=3)
    print(f"  C --serve, 3 browsers: p99 {C['p99_us']:.1f} µs, median {C['median_us']:.1f} µs, "
          f"{C['missed']} missed of {C['periods']} ({a.minutes:g} min; redraws per tab {C['draws']})")
    ok = True
    allowed = max(0.25 * B["p99_us"], 20.0)
    d = C["p99_us"] - B["p99_us"]
    met = d <= allowed
    ok &= met
    print(f"target 1: p99 with 3 clients − without = {d:+.1f} µs (allowed {allowed:.1f} µs): "
          f"{'met' if met else 'NOT met'}")
    lat = C["latency_ms"]
    med = statistics.median(lat) if lat else float("nan")
    met = bool(lat) and med <= 200.0
    ok &= met
    print(f"target 2: scope latency median {med:.1f} ms over {len(lat)} rows "
          f"(p95 {sorted(lat)[int(0.95 * len(lat))] if lat else float('nan'):.1f} ms; ≤ 200): "
          f"{'met' if met else 'NOT met'}")
    fp = C.get("first_paint_ms")
    met = fp is not None and fp <= 1000.0
    ok &= met
    print(f"          first contentful paint {fp if fp is not None else float('nan'):.0f} ms (≤ 1000): "
          f"{'met' if met else 'NOT met'}")
    growth = (C["rss_end_kb"] - C["rss_start_kb"]) / 1024.0
    met = growth <= 5.0
    ok &= met
    print(f"target 3: RSS {C['rss_start_kb'] / 1024:.1f} → {C['rss_end_kb'] / 1024:.1f} MB over "
          f"{a.minutes:g} min, growth {growth:+.2f} MB (≤ 5): {'met' if met else 'NOT met'}")
    print("all targets met" if ok else "some targets NOT met")


if __name__ == "__main__":
    main()
