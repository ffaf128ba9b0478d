"""Speed of the robot wire protocol against ``handmimic sim`` (issue 5 targets).

Run: ``.venv/bin/python benchmarks/bench_protocol.py [--json] [--duration S] [--rate N] [--n N]``

The server runs as its own process (``handmimic sim --headless``, physics
stepping in real time, speed limit and watchdog on, as in use) on 127.0.0.1.

* ``round trip``: a blocking client sends one command and waits for its
  ``state``, ``--n`` times (after 200 warm-up commands); p50 and p99 of
  send-to-reply in ms. Target p50 <= 0.5 ms, p99 <= 2 ms. The same through
  :class:`RobotLink` (its own latency statistics) is reported beside it.
* ``sustained``: ``--rate`` commands per second (default 1000) for
  ``--duration`` s (default 60), paced by the client; achieved rate, errors,
  and the server process's resident memory (psutil) after a 5 s warm-up and
  at the end. Target: the rate is held and memory does not grow (< 5 MB).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import psutil

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from handmimic.robot.client import RobotLink  # noqa: E402


def _free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def start_server(port: int) -> subprocess.Popen:
    exe = [sys.executable, "-c", "from handmimic.cli import main; main()", "sim", "--headless",
           "--listen", f"127.0.0.1:{port}", "--watchdog", "2"]
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen(exe, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    t_end = time.monotonic() + 60
    while time.monotonic() < t_end:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return proc
        except OSError:
            if proc.poll() is not None:
                raise RuntimeError(proc.stdout.read().decode())
            time.sleep(0.1)
    raise RuntimeError("the server did not start")


class Client:
    def __init__(self, port: int):
        self.s = socket.create_connection(("127.0.0.1", port))
        self.s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.f = self.s.makefile("rb")
        self.s.sendall(b'{"type":"hello","version":1}\n')
        assert json.loads(self.f.readline())["type"] == "welcome"
        self.seq = 0

    def command(self, joints: dict) -> dict:
        self.seq += 1
        self.s.sendall((json.dumps({"type": "command", "seq": self.seq, "t": time.time(), "joints": joints},
                                   separators=(",", ":")) + "\n").encode())
        return json.loads(self.f.readline())

    def close(self):
        self.s.close()


def _posture(i: int) -> dict:
    a = 30 + 25 * np.sin(i * 0.01)
    return {"index_mcp": a, "index_pip": a, "middle_mcp": a, "ring_mcp": a, "thumb_ip": a}


def bench_round_trip(port: int, n: int) -> list[dict]:
    c = Client(port)
    for i in range(200):
        c.command(_posture(i))
    rtt = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter()
        r = c.command(_posture(i))
        rtt[i] = (time.perf_counter() - t0) * 1000
        assert r["type"] == "state"
    c.close()
    rows = [{"case": "round trip (blocking socket)", "n": n, "p50_ms": float(np.percentile(rtt, 50)),
             "p99_ms": float(np.percentile(rtt, 99)), "max_ms": float(rtt.max()),
             "target": "p50<=0.5, p99<=2", "ok": bool(np.percentile(rtt, 50) <= 0.5 and np.percentile(rtt, 99) <= 2)}]
    link = RobotLink(f"tcp://127.0.0.1:{port}")
    link.wait_connected(5)
    for i in range(n):
        seq = link.seq
        link.send(_posture(i))
        link.wait_state(seq_after=seq, timeout=2)
    lat = link.latency_ms()
    link.close()
    rows.append({"case": "round trip (RobotLink)", "n": lat["n"], "p50_ms": lat["p50"], "p99_ms": lat["p99"],
                 "max_ms": lat["max"], "target": "p50<=0.5, p99<=2",
                 "ok": bool(lat["p50"] <= 0.5 and lat["p99"] <= 2)})
    return rows


def bench_sustained(port: int, proc: subprocess.Popen, rate: float, duration: float) -> dict:
    ps = psutil.Process(proc.pid)
    c = Client(port)
    period = 1.0 / rate
    sent = errors = 0
    rss = []
    warm = min(5.0, duration / 4)
    t0 = time.perf_counter()
    next_t = t0
    next_sample = t0 + warm
    rss_start = None
    while True:
        now = time.perf_counter()
        if now - t0 >= duration:
            break
        if now < next_t:
            if next_t - now > 0.0005:
                time.sleep(next_t - now - 0.0003)
            continue
        next_t += period
        if next_t < now - 0.1:  # fell far behind: do not burst to catch up
            next_t = now
        r = c.command(_posture(sent))
        sent += 1
        errors += r["type"] != "state"
        if now >= next_sample:
            m = ps.memory_info().rss / 2**20
            rss.append(m)
            if rss_start is None:
                rss_start = m
            next_sample += 1.0
    elapsed = time.perf_counter() - t0
    c.close()
    rss_end = ps.memory_info().rss / 2**20
    rss_start = rss_start if rss_start is not None else rss_end
    tail = np.array(rss[len(rss) // 2:]) if len(rss) >= 4 else np.array([rss_end])
    achieved = sent / elapsed
    growth = rss_end - rss_start
    return {"case": f"sustained {rate:.0f} cmd/s for {duration:.0f} s", "sent": sent, "errors": errors,
            "achieved_per_s": achieved, "rss_start_mb": rss_start, "rss_end_mb": rss_end,
            "rss_growth_mb": growth, "rss_second_half_range_mb": float(tail.max() - tail.min()),
            "target": f">= {0.99 * rate:.0f}/s, 0 errors, growth < 5 MB",
            "ok": bool(achieved >= 0.99 * rate and errors == 0 and growth < 5.0)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    ap.add_argument("--duration", type=float, default=60.0, help="seconds of the sustained run (default 60)")
    ap.add_argument("--rate", type=float, default=1000.0, help="commands per second of the sustained run")
    ap.add_argument("--n", type=int, default=5000, help="round trips measured")
    args = ap.parse_args(argv)
    port = _free_port()
    proc = start_server(port)
    try:
        rows = bench_round_trip(port, args.n)
        sustained = bench_sustained(port, proc, args.rate, args.duration)
    finally:
        proc.send_signal(2)
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
    result = {"benchmark": "protocol", "python": platform.python_version(), "cpu": platform.processor() or platform.machine(),
              "cores": os.cpu_count(), "round_trip": rows, "sustained": sustained}
    if args.json:
        print(json.dumps(result))
        return 0
    print(f"{'case':34} {'n':>6} {'p50 ms':>8} {'p99 ms':>8} {'max ms':>8}  target            ok")
    for r in rows:
        print(f"{r['case']:34} {r['n']:>6} {r['p50_ms']:8.3f} {r['p99_ms']:8.3f} {r['max_ms']:8.2f}  {r['target']:17} {r['ok']}")
    s = sustained
    print(f"\n{s['case']}: sent {s['sent']} ({s['achieved_per_s']:.1f}/s), errors {s['errors']}, "
          f"server RSS {s['rss_start_mb']:.1f} -> {s['rss_end_mb']:.1f} MB (growth {s['rss_growth_mb']:+.2f} MB, "
          f"second-half range {s['rss_second_half_range_mb']:.2f} MB); target {s['target']}: {s['ok']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
