"""The simulator server over real TCP on 127.0.0.1, and the RobotLink client against it."""

import json
import socket
import threading
import time

import numpy as np
import pytest

from handmimic.cli import main
from handmimic.robot.client import RobotLink
from handmimic.sim.server import SimServer


class Line:
    """A raw protocol connection: send a line, read a reply."""

    def __init__(self, port):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.buf = b""

    def send(self, raw):
        self.s.sendall(raw if isinstance(raw, bytes) else raw.encode())

    def ask(self, obj_or_line):
        line = obj_or_line if isinstance(obj_or_line, (bytes, str)) else json.dumps(obj_or_line)
        self.send((line if isinstance(line, bytes) else line.encode()) + b"\n")
        return self.read()

    def read(self):
        while b"\n" not in self.buf:
            data = self.s.recv(65536)
            if not data:
                raise ConnectionError("closed")
            self.buf += data
        line, self.buf = self.buf.split(b"\n", 1)
        return json.loads(line)

    def close(self):
        self.s.close()


@pytest.fixture(scope="module")
def server():
    srv = SimServer(port=0, max_speed_deg_s=None, watchdog_s=None)
    srv.start()
    yield srv
    srv.stop()


def wait_for(pred, timeout=5.0):
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if pred():
            return True
        time.sleep(0.01)
    return False


def test_round_trip_hello_command_state(server):
    c = Line(server.port)
    w = c.ask({"type": "hello", "version": 1})
    assert w["type"] == "welcome" and w["robot"] == "disthand" and len(w["joints"]) == 16
    j = {d["name"]: (d["min"], d["max"]) for d in w["joints"]}
    assert j["index_pip"] == (0.0, 100.0)
    st = c.ask({"type": "command", "seq": 1, "t": time.time(), "joints": {"index_mcp": 45.0, "ring_pip": 30.0}})
    assert st["type"] == "state" and st["seq"] == 1
    assert st["applied"]["index_mcp"] == 45.0 and st["applied"]["ring_pip"] == 30.0
    assert set(st["measured"]) == set(j)
    # the simulated finger gets there (index_mcp stops earlier, on the glass)
    assert wait_for(lambda: abs(server.joint_positions_deg()["ring_pip"] - 30.0) < 2.0)
    assert 10.0 < server.joint_positions_deg()["index_mcp"] <= 46.0
    c.ask({"type": "command", "seq": 2, "joints": {"index_mcp": 0.0, "ring_pip": 0.0}})
    c.close()


BAD_LINES = [
    (b"\xc3\x28", "bad_utf8"),
    (b"this is not json", "bad_json"),
    (b'"a string"', "not_object"),
    (b'{"seq":3}', "missing_field"),
    (b'{"type":"reboot"}', "unknown_type"),
    (b'{"type":"command","seq":3,"joints":{"little_mcp":10}}', "unknown_joint"),
    (b'{"type":"command","seq":3,"joints":{"index_mcp":NaN}}', "not_finite"),
    (b'{"type":"command","seq":3,"joints":{"index_mcp":1e400}}', "not_finite"),
    (b'{"type":"command","seq":3}', "missing_field"),
    (b'{"type":"command","seq":3.5,"joints":{}}', "bad_field"),
]


def test_each_bad_message_is_answered_and_the_connection_stays_usable(server):
    c = Line(server.port)
    c.ask({"type": "hello", "version": 1})
    for line, code in BAD_LINES:
        r = c.ask(line)
        assert r["type"] == "error" and r["code"] == code, (line, r)
        ok = c.ask({"type": "command", "seq": 10, "joints": {"middle_abd": 5.0}})
        assert ok["type"] == "state" and ok["applied"]["middle_abd"] == 5.0
    # a line over 64 KiB: one error, the rest of the line dropped, the connection goes on
    c.send(b'{"type":"command","seq":4,"joints":{"index_mcp":' + b" " * (70 * 1024))
    c.send(b"1}\n")
    r = c.read()
    assert r["type"] == "error" and r["code"] == "line_too_long"
    ok = c.ask({"type": "command", "seq": 11, "joints": {"middle_abd": 0.0}})
    assert ok["type"] == "state" and ok["seq"] == 11
    c.close()
    # and the server serves new connections
    c2 = Line(server.port)
    assert c2.ask({"type": "ping", "seq": 1})["type"] == "pong"
    c2.close()


def test_a_client_that_vanishes_mid_line_does_not_hurt_the_server(server):
    c = Line(server.port)
    c.send(b'{"type":"command","se')
    c.close()
    c2 = Line(server.port)
    assert c2.ask({"type": "hello", "version": 1})["type"] == "welcome"
    c2.close()


def test_token_refusal():
    with SimServer(port=0, token="let-me-in", max_speed_deg_s=None, watchdog_s=None) as srv:
        c = Line(srv.port)
        assert c.ask({"type": "command", "seq": 1, "joints": {"index_mcp": 30}})["code"] == "unauthorized"
        r = c.ask({"type": "hello", "version": 1, "token": "guess"})
        assert r["type"] == "error" and r["code"] == "bad_token"
        assert c.ask({"type": "command", "seq": 2, "joints": {"index_mcp": 30}})["code"] == "bad_token"
        assert srv.safety.goal.max() == 0.0  # nothing was taken
        c.close()
        # the client with a wrong token never connects and says why
        bad = RobotLink(srv.url, token="guess", backoff_s=(0.05, 0.1))
        time.sleep(0.3)
        assert not bad.connected and bad.last_error["code"] == "bad_token"
        bad.close()
        good = RobotLink(srv.url, token="let-me-in")
        assert good.wait_connected(3)
        good.send({"index_mcp": 30.0})
        st = good.wait_state(timeout=3)
        assert st["applied"]["index_mcp"] == 30.0
        good.close()


def test_client_latest_wins_latency_and_client_side_safety(server):
    link = RobotLink(server.url)
    assert link.wait_connected(3)
    for i in range(200):
        link.send({"thumb_ip": float(i % 50), "index_abd": -5.0})
    link.send({"thumb_ip": 33.0, "index_abd": 500.0, "index_mcp": float("nan")})
    assert wait_for(lambda: link.last_state is not None and link.last_state["applied"]["thumb_ip"] == 33.0)
    st = link.last_state
    assert st["applied"]["index_abd"] == 20.0  # clamped by the client to the welcome's limits
    assert link.refused == 1  # the NaN was dropped, not sent
    lat = link.latency_ms()
    assert lat["n"] >= 1 and 0 < lat["p50"] <= lat["p99"]
    with pytest.raises(ValueError, match="unknown robot joints"):
        link.send({"little_mcp": 1.0})
    link.send({"thumb_ip": 0.0, "index_abd": 0.0})
    link.close()
    assert not link.connected


def test_client_opens_the_hand_when_the_caller_goes_quiet(server):
    link = RobotLink(server.url, idle_s=0.2, on_idle="open")
    assert link.wait_connected(3)
    link.send({"index_mcp": 40.0})
    i = server.desc.joint_names.index("index_mcp")
    assert wait_for(lambda: server.safety.goal[i] == 40.0)
    # no send() for 0.2 s: the link itself sends the open posture (the server's watchdog is off here)
    assert wait_for(lambda: server.safety.goal[i] == 0.0)
    link.close()


def test_send_never_blocks_even_without_a_server():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nobody listens there
    link = RobotLink(f"tcp://127.0.0.1:{port}", backoff_s=(0.01, 0.05))
    t0 = time.perf_counter()
    for _ in range(1000):
        link.send({"index_mcp": 10.0})
    assert time.perf_counter() - t0 < 2.0 and not link.connected  # 1000 sends: ~10 ms when nothing blocks
    link.close()


def test_reconnection_after_a_server_restart():
    srv = SimServer(port=0, max_speed_deg_s=None, watchdog_s=None)
    port = srv.start()
    link = RobotLink(f"tcp://127.0.0.1:{port}", backoff_s=(0.02, 0.2))
    assert link.wait_connected(3)
    link.send({"middle_mcp": 20.0})
    assert link.wait_state(timeout=3)["applied"]["middle_mcp"] == 20.0
    srv.stop()
    assert wait_for(lambda: not link.connected, 3)
    link.send({"middle_mcp": 35.0})  # while the server is away: kept as the latest
    srv2 = SimServer(port=port, max_speed_deg_s=None, watchdog_s=None)
    srv2.start()
    try:
        assert link.wait_connected(5)
        assert wait_for(lambda: srv2.safety.goal[srv2.desc.joint_names.index("middle_mcp")] == 35.0, 5)
        seq = link.seq
        link.send({"middle_mcp": 36.0})
        assert link.wait_state(seq_after=seq, timeout=3)["applied"]["middle_mcp"] == 36.0
        assert link.reconnects >= 1
    finally:
        link.close()
        srv2.stop()


def test_speed_limit_and_watchdog_over_the_wire():
    # realtime=False: the server's clock is the simulation's, stepped here, so no sleeps
    srv = SimServer(port=0, realtime=False, max_speed_deg_s=100.0, watchdog_s=0.3, on_watchdog="open")
    srv.start()
    try:
        c = Line(srv.port)
        c.ask({"type": "hello", "version": 1})
        st = c.ask({"type": "command", "seq": 1, "joints": {"ring_mcp": 80.0}})
        assert st["target"]["ring_mcp"] == 80.0 and st["applied"]["ring_mcp"] == 0.0
        srv.step(0.2)
        st = c.ask({"type": "command", "seq": 2, "joints": {}})  # keep-alive
        assert st["applied"]["ring_mcp"] == pytest.approx(20.0, abs=0.6) and st["watchdog"] is False
        srv.step(0.25)
        assert srv.joint_positions_deg()["ring_mcp"] > 30.0  # the finger follows its set point
        srv.step(0.5)  # no command for 0.3 s: the watchdog opens the hand (speed limited)
        assert srv.safety.watchdog_tripped and srv.safety.goal.max() == 0.0
        st = c.ask({"type": "command", "seq": 3, "joints": {}})
        assert st["watchdog"] is True and st["target"]["ring_mcp"] == 0.0
        assert st["applied"]["ring_mcp"] < 30.0  # on its way back down
        c.close()
    finally:
        srv.stop()


def test_realtime_physics_goes_on_after_a_stall():
    with SimServer(port=0, watchdog_s=None) as srv:
        with srv.lock:  # the physics thread waits here, as it would behind a debugger or an overload
            time.sleep(0.6)
        t = srv.sim.time
        assert wait_for(lambda: srv.sim.time > t + 0.2, 5)  # it skipped the lost time and runs on
        assert srv.stalls >= 1


def test_render_is_an_rgb_image_of_the_posture():
    srv = SimServer(port=0, realtime=False, max_speed_deg_s=None, watchdog_s=None)
    open_img = srv.render(320, 240)
    assert open_img.shape == (240, 320, 3) and open_img.dtype == np.uint8 and open_img.std() > 10
    srv.safety.command(srv.desc.pose("closed"), srv.sim.time)
    srv.step(0.6)
    closed = srv.joint_positions_deg()
    assert closed["index_mcp"] > 30
    assert np.abs(srv.render(320, 240).astype(int) - open_img).mean() > 1.0


def test_cli_serves_until_stopped_and_records(tmp_path):
    from handmimic.commands.sim import run

    stop = threading.Event()
    lines = []
    out = tmp_path / "rec.mp4"
    th = threading.Thread(target=lambda: lines.append(run("127.0.0.1:0", headless=True, record=str(out),
                                                          stop_event=stop, echo=lines.append)))
    th.start()
    assert wait_for(lambda: lines, 10)
    port = int(lines[0].split("tcp://127.0.0.1:")[1].split(";")[0])
    c = Line(port)
    assert c.ask({"type": "hello", "version": 1})["type"] == "welcome"
    c.close()
    time.sleep(0.5)
    stop.set()
    th.join(10)
    stats = lines[-1]
    assert stats["connections"] == 1 and stats["frames"] >= 1  # how many depends on the machine's load
    import cv2

    cap = cv2.VideoCapture(str(out))
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == stats["frames"]
    assert int(cap.get(cv2.CAP_PROP_FRAME_WIDTH)) == 640


def test_record_to_a_folder_writes_pngs(tmp_path):
    import cv2

    srv = SimServer(port=0, realtime=False, watchdog_s=None, record=tmp_path / "frames", record_fps=30)
    srv.start()
    srv.step(0.5)
    srv.stop()
    pngs = sorted((tmp_path / "frames").glob("*.png"))
    assert len(pngs) == srv.recording_frames and 15 <= len(pngs) <= 16  # 30 fps of simulated time
    assert cv2.imread(str(pngs[0])).shape == (480, 640, 3)


@pytest.mark.parametrize("argv, msg", [(["sim", "--listen", "127.0.0.1:notaport"], "HOST:PORT"),
                                        (["sim", "--robot", "nohand", "--headless"], "unknown robot")])
def test_cli_bad_input_is_one_line(capsys, argv, msg):
    assert main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and msg in err[0]
