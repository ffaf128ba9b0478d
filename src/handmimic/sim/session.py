"""One protocol connection's logic, without sockets (docs/protocol.md).

:class:`Session` turns each received line into the replies to send. The server
gives every connection one; the tests and the fuzz test drive it directly.
"""

from __future__ import annotations

import hmac
from typing import Callable

from handmimic.robot import protocol
from handmimic.robot.protocol import ProtocolError
from handmimic.robot.safety import JointError, SafetyController, check_joints


class Session:
    """Protocol state of one connection.

    Parameters
    ----------
    safety : the server's :class:`SafetyController` (shared by all connections)
    clock : seconds on the safety controller's clock
    measured : the measured joint positions, degrees (may be None)
    token : the token a hello must carry, or None for an open server
    """

    def __init__(
        self,
        safety: SafetyController,
        clock: Callable[[], float],
        measured: Callable[[], dict | None] = lambda: None,
        token: str | None = None,
        server_name: str = "handmimic-sim",
    ):
        self.safety = safety
        self.clock = clock
        self.measured = measured
        self.token = token
        self.server_name = server_name
        self.names = set(safety.names)
        self.authorized = token is None
        self.refused = False  # a wrong token was given: no command on this connection
        self.commands = 0
        self.errors = 0

    def _err(self, code: str, message: str, seq=None) -> dict:
        self.errors += 1
        return protocol.error(code, message, seq)

    def handle(self, item) -> list[dict]:
        """One line (bytes) or a :class:`ProtocolError` from the line reader -> replies."""
        if isinstance(item, ProtocolError):
            return [self._err(item.code, str(item), item.seq)]
        try:
            msg = protocol.parse(item)
        except ProtocolError as e:
            return [self._err(e.code, str(e), e.seq)]
        typ = msg["type"]
        if typ == "hello":
            return [self._hello(msg)]
        if typ == "ping":
            reply = {"type": "pong", "t": self.clock()}
            if "seq" in msg:
                reply["seq"] = msg["seq"]
            return [reply]
        return [self._command(msg)]

    def _hello(self, msg: dict) -> dict:
        if msg["version"] != protocol.VERSION:
            return self._err("bad_version", f"this server speaks protocol version {protocol.VERSION}, not {msg['version']}")
        if self.token is not None:
            given = msg.get("token")
            ok = isinstance(given, str) and hmac.compare_digest(given.encode(), self.token.encode())
            if self.refused or not ok:
                self.refused = True
                self.authorized = False
                return self._err("bad_token", "wrong token: this connection takes no command; reconnect with the right token")
            self.authorized = True
        cfg = self.safety.config
        return {
            "type": "welcome",
            "version": protocol.VERSION,
            "server": self.server_name,
            "robot": self.safety.desc.name,
            "joints": self.safety.desc.welcome_joints(),
            "max_speed_deg_s": cfg.max_speed_deg_s,
            "watchdog_s": cfg.watchdog_s,
            "on_watchdog": cfg.on_watchdog,
        }

    def _command(self, msg: dict) -> dict:
        seq = msg["seq"]
        if self.refused:
            return self._err("bad_token", "this connection gave a wrong token and takes no command", seq)
        if not self.authorized:
            return self._err("unauthorized", "send a hello with the server's token first", seq)
        try:
            joints = check_joints(msg["joints"], self.names)
        except JointError as e:
            return self._err(e.code, str(e), seq)
        t = self.clock()
        res = self.safety.command(joints, t)
        self.commands += 1
        reply = {"type": "state", "seq": seq, "t": t, "applied": res["applied"], "target": res["target"],
                 "clamped": res["clamped"], "watchdog": res["resumed"]}
        meas = self.measured()
        if meas is not None:
            reply["measured"] = meas
        return reply
