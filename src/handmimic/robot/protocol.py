"""The robot wire protocol, version 1 (DESIGN.md contract 5; see docs/protocol.md).

Newline-delimited JSON over TCP, UTF-8, one object per line, at most
:data:`MAX_LINE` bytes per line. This module is the parser and the encoder used
by both ends; it does no I/O. :func:`parse` turns one received line into a dict
or raises :class:`ProtocolError` whose ``code`` the server sends back in an
``error`` message.
"""

from __future__ import annotations

import json
import math

VERSION = 1
MAX_LINE = 64 * 1024  # bytes, newline excluded

CLIENT_TYPES = ("hello", "command", "ping")
SERVER_TYPES = ("welcome", "state", "pong", "error")

# Every error code a server sends (docs/protocol.md lists them with their meaning).
ERROR_CODES = {
    "bad_utf8": "the line is not valid UTF-8",
    "bad_json": "the line is not one JSON value",
    "not_object": "the JSON value is not an object",
    "missing_field": "a required field is absent",
    "bad_field": "a field has the wrong type",
    "unknown_type": "'type' names no message of this protocol",
    "unknown_joint": "a joint name the robot does not have",
    "not_finite": "a number is NaN or infinite",
    "line_too_long": "a line over 64 KiB (the rest of that line is dropped)",
    "bad_version": "the hello asks for a protocol version the server does not speak",
    "bad_token": "the hello's token is wrong; no command is taken on this connection",
    "unauthorized": "a command before an accepted hello on a server that requires a token",
}


class ProtocolError(ValueError):
    """A message that breaks the protocol; ``code`` is one of :data:`ERROR_CODES`."""

    def __init__(self, code: str, message: str, seq=None):
        super().__init__(message)
        self.code = code
        self.seq = seq


def _no_constants(name: str):
    # json accepts NaN, Infinity and -Infinity by default; the protocol does not.
    raise ProtocolError("not_finite", f"{name} is not allowed; send finite numbers")


def _finite(x) -> bool:
    """True when no float inside ``x`` is NaN or infinite (1e999 parses to inf)."""
    if isinstance(x, float):
        return math.isfinite(x)
    if isinstance(x, dict):
        return all(_finite(v) for v in x.values())
    if isinstance(x, list):
        return all(_finite(v) for v in x)
    return True


def parse(line: bytes | str) -> dict:
    """One line (without its newline) -> a message dict with a known ``type``.

    Checks the envelope: UTF-8, JSON, an object, finite numbers, a known
    ``type`` and that type's required fields and their types. Joint names are
    checked by the receiver, which knows the robot.
    """
    if isinstance(line, (bytes, bytearray, memoryview)):
        if len(line) > MAX_LINE:
            raise ProtocolError("line_too_long", f"line of {len(line)} bytes is over {MAX_LINE}")
        try:
            text = bytes(line).decode("utf-8")
        except UnicodeDecodeError:
            raise ProtocolError("bad_utf8", "the line is not valid UTF-8") from None
    else:
        text = line
    try:
        msg = json.loads(text, parse_constant=_no_constants)
    except ProtocolError:
        raise
    except (ValueError, RecursionError):
        raise ProtocolError("bad_json", "the line is not valid JSON") from None
    if not isinstance(msg, dict):
        raise ProtocolError("not_object", "a message must be a JSON object")
    seq = msg.get("seq")
    if not (isinstance(seq, int) and not isinstance(seq, bool)):
        seq = None
    try:
        finite = _finite(msg)
    except RecursionError:
        raise ProtocolError("bad_json", "the message nests too deeply") from None
    if not finite:
        raise ProtocolError("not_finite", "numbers must be finite (no NaN or infinity)", seq)
    typ = msg.get("type")
    if typ is None:
        raise ProtocolError("missing_field", "missing field 'type'", seq)
    if not isinstance(typ, str):
        raise ProtocolError("bad_field", "'type' must be a string", seq)
    if typ == "hello":
        if "version" not in msg:
            raise ProtocolError("missing_field", "hello: missing field 'version'", seq)
        v = msg["version"]
        if isinstance(v, bool) or not isinstance(v, int):
            raise ProtocolError("bad_field", "hello: 'version' must be an integer", seq)
        tok = msg.get("token")
        if tok is not None and not isinstance(tok, str):
            raise ProtocolError("bad_field", "hello: 'token' must be a string or null", seq)
    elif typ == "command":
        for f in ("seq", "joints"):
            if f not in msg:
                raise ProtocolError("missing_field", f"command: missing field {f!r}", seq)
        if seq is None:
            raise ProtocolError("bad_field", "command: 'seq' must be an integer", None)
        if not isinstance(msg["joints"], dict):
            raise ProtocolError("bad_field", "command: 'joints' must be an object of joint name -> degrees", seq)
        t = msg.get("t")
        if t is not None and (isinstance(t, bool) or not isinstance(t, (int, float))):
            raise ProtocolError("bad_field", "command: 't' must be a number of seconds", seq)
    elif typ == "ping":
        pass
    else:
        raise ProtocolError("unknown_type", f"unknown message type {typ[:40]!r}", seq)
    return msg


def encode(msg: dict) -> bytes:
    """A message dict -> one line of bytes, newline included (compact, finite numbers only)."""
    return (json.dumps(msg, separators=(",", ":"), allow_nan=False) + "\n").encode("utf-8")


def error(code: str, message: str, seq=None) -> dict:
    msg = {"type": "error", "code": code, "message": message}
    if seq is not None:
        msg["seq"] = seq
    return msg


class LineReader:
    """Splits a byte stream into lines, enforcing :data:`MAX_LINE`.

    ``feed(data)`` returns a list of items: a ``bytes`` line (newline stripped,
    a trailing CR too), or a :class:`ProtocolError` for a line over the limit;
    the rest of such a line is skipped up to its newline, so the stream
    stays usable.
    """

    def __init__(self, max_line: int = MAX_LINE):
        self.max_line = max_line
        self.buf = bytearray()
        self.skipping = False

    def feed(self, data: bytes) -> list:
        out = []
        start = 0
        while True:
            nl = data.find(b"\n", start)
            if nl < 0:
                if not self.skipping:
                    self.buf += data[start:]
                    if len(self.buf) > self.max_line:
                        out.append(ProtocolError("line_too_long", f"line over {self.max_line} bytes; the rest of it is dropped"))
                        self.buf.clear()
                        self.skipping = True
                return out
            if self.skipping:
                self.skipping = False
            else:
                self.buf += data[start:nl]
                if len(self.buf) > self.max_line:
                    out.append(ProtocolError("line_too_long", f"line over {self.max_line} bytes"))
                else:
                    line = bytes(self.buf)
                    if line.endswith(b"\r"):
                        line = line[:-1]
                    if line.strip():
                        out.append(line)
                self.buf.clear()
            start = nl + 1


def parse_reply(line: bytes | str) -> dict:
    """A server's line -> a message dict (lenient: any object with a string ``type``)."""
    try:
        msg = json.loads(line)
    except (ValueError, RecursionError):
        raise ProtocolError("bad_json", "the server sent a line that is not JSON") from None
    if not isinstance(msg, dict) or not isinstance(msg.get("type"), str):
        raise ProtocolError("not_object", "the server sent a message without a type")
    return msg
