"""`bench speed`'s simulator server runs in a process of its own: it serves commands and goes away."""

import json
import socket

from handmimic.eval.speed import _ServerProcess


def test_server_process_serves_a_command_and_stops():
    srv = _ServerProcess(avoid_core=None)
    try:
        s = socket.create_connection(("127.0.0.1", srv.port), timeout=10)
        f = s.makefile("rwb")
        f.write(b'{"type":"hello","version":1}\n')
        f.write(b'{"type":"command","seq":1,"joints":{"index_mcp":10.0}}\n')
        f.flush()
        replies = [json.loads(f.readline()) for _ in range(2)]
        s.close()
        assert [r["type"] for r in replies] == ["welcome", "state"]
        assert srv._p.is_alive()
    finally:
        srv.stop()
    assert not srv._p.is_alive()
    # the port is free again: nobody listens there any more
    try:
        socket.create_connection(("127.0.0.1", srv.port), timeout=1).close()
        listening = True
    except OSError:
        listening = False
    assert not listening


def test_format_speed_names_the_distortion_and_the_p99_ratio():
    from handmimic.eval.speed import format_speed

    r = {"size": "640x480", "frames": 50, "repeats": 3, "distortion": True, "pipeline_ms_median": 10.0,
         "pipeline_ms_p99": 25.0, "p99_over_median": 2.5, "fps": 100.0, "paper_fps": 10,
         "cpu_ms_median": 8.0, "cpu_ms_p99": 12.5,
         "per_stage_ms": {"track_left": {"median": 4.0, "p99": 9.0}}}
    text = format_speed(r)
    assert "(lens distortion)" in text and "p99 / median: 2.50" in text and "| track_left | 4.000 | 9.000 |" in text
    assert "median 8.000 ms, p99 12.500 ms" in text
    for k in ("distortion", "p99_over_median", "cpu_ms_median", "cpu_ms_p99"):  # an older result: no such lines
        r.pop(k)
    text = format_speed(r)
    assert "distortion" not in text and "p99 / median" not in text and "CPU time" not in text
