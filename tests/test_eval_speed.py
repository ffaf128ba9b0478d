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
