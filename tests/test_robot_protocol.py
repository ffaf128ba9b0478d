"""The wire protocol's parser, line reader and session logic, without sockets; with a fuzz test."""

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from handmimic.robot import protocol
from handmimic.robot.description import RobotDescription
from handmimic.robot.protocol import ERROR_CODES, MAX_LINE, LineReader, ProtocolError, parse
from handmimic.robot.safety import SafetyConfig, SafetyController
from handmimic.sim.session import Session

DESC = RobotDescription.load("disthand")


def _session(token=None, max_speed=None):
    safety = SafetyController(DESC, SafetyConfig(max_speed_deg_s=max_speed, watchdog_s=None))
    clock = iter(range(10**9)).__next__
    return Session(safety, lambda: float(clock()) * 0.01, token=token)


def _one(session, line):
    (reply,) = session.handle(line if isinstance(line, bytes) else line.encode())
    return reply


def test_hello_welcome_command_state():
    s = _session()
    w = _one(s, '{"type":"hello","version":1}')
    assert w["type"] == "welcome" and w["version"] == 1 and w["robot"] == "disthand"
    assert [j["name"] for j in w["joints"]] == DESC.joint_names
    assert all(set(j) == {"name", "min", "max"} for j in w["joints"])
    st_ = _one(s, '{"type":"command","seq":5,"t":0.1,"joints":{"index_mcp":30,"index_pip":500}}')
    assert st_["type"] == "state" and st_["seq"] == 5
    assert st_["applied"]["index_mcp"] == 30 and st_["applied"]["index_pip"] == 100  # clamped
    assert st_["clamped"] == ["index_pip"]
    assert set(st_["applied"]) == set(DESC.joint_names)
    pong = _one(s, '{"type":"ping","seq":9}')
    assert pong["type"] == "pong" and pong["seq"] == 9 and isinstance(pong["t"], float)


BAD = [
    (b"\xff\xfe not utf-8", "bad_utf8"),
    (b"{not json", "bad_json"),
    (b"[1, 2]", "not_object"),
    (b'{"version":1}', "missing_field"),
    (b'{"type":"dance"}', "unknown_type"),
    (b'{"type":"command","seq":1,"joints":{"pinky_mcp":10}}', "unknown_joint"),
    (b'{"type":"command","seq":1,"joints":{"index_mcp":NaN}}', "not_finite"),
    (b'{"type":"command","seq":1,"joints":{"index_mcp":Infinity}}', "not_finite"),
    (b'{"type":"command","seq":1,"joints":{"index_mcp":-1e999}}', "not_finite"),
    (b'{"type":"command","joints":{"index_mcp":1}}', "missing_field"),
    (b'{"type":"command","seq":1}', "missing_field"),
    (b'{"type":"hello"}', "missing_field"),
    (b'{"type":"command","seq":"one","joints":{}}', "bad_field"),
    (b'{"type":"command","seq":1,"joints":[1]}', "bad_field"),
    (b'{"type":"command","seq":1,"joints":{"index_mcp":"ten"}}', "bad_field"),
    (b'{"type":"command","seq":1,"joints":{"index_mcp":true}}', "bad_field"),
    (b'{"type":"hello","version":2}', "bad_version"),
    (b'{"type":7}', "bad_field"),
]


@pytest.mark.parametrize("line, code", BAD)
def test_each_bad_message_gets_its_error_and_the_session_goes_on(line, code):
    s = _session()
    r = _one(s, line)
    assert r["type"] == "error" and r["code"] == code, r
    assert code in ERROR_CODES and r["message"]
    # a bad command applies nothing; the next good command is served
    ok = _one(s, '{"type":"command","seq":2,"joints":{"index_mcp":12}}')
    assert ok["type"] == "state" and ok["applied"]["index_mcp"] == 12
    assert ok["applied"]["index_pip"] == 0


def test_error_carries_the_seq_when_there_is_one():
    r = _one(_session(), '{"type":"command","seq":77,"joints":{"nope":1}}')
    assert r["seq"] == 77


def test_token_refusal_and_acceptance():
    s = _session(token="s3cret")
    assert _one(s, '{"type":"command","seq":1,"joints":{}}')["code"] == "unauthorized"
    assert _one(s, '{"type":"hello","version":1,"token":"wrong"}')["code"] == "bad_token"
    assert _one(s, '{"type":"command","seq":2,"joints":{"index_mcp":5}}')["code"] == "bad_token"
    # refused for good on that connection, even with the right token afterwards
    assert _one(s, '{"type":"hello","version":1,"token":"s3cret"}')["code"] == "bad_token"
    assert s.safety.goal.max() == 0
    s2 = _session(token="s3cret")
    assert _one(s2, '{"type":"hello","version":1}')["code"] == "bad_token"  # no token at all
    s3 = _session(token="s3cret")
    assert _one(s3, '{"type":"hello","version":1,"token":"s3cret"}')["type"] == "welcome"
    assert _one(s3, '{"type":"command","seq":2,"joints":{"index_mcp":5}}')["type"] == "state"


def test_line_reader_splits_and_skips_oversized_lines():
    r = LineReader()
    assert r.feed(b'{"a":1}\r\n{"b"') == [b'{"a":1}']
    assert r.feed(b':2}\n\n') == [b'{"b":2}']
    big = b"x" * (MAX_LINE + 10)
    out = r.feed(big[:40000]) + r.feed(big[40000:]) + r.feed(b'tail of the big line\n{"c":3}\n')
    assert len(out) == 2 and isinstance(out[0], ProtocolError) and out[0].code == "line_too_long"
    assert out[1] == b'{"c":3}'
    exact = b"y" * MAX_LINE + b"\n"
    assert r.feed(exact) == [b"y" * MAX_LINE]


def test_encode_refuses_nan_and_is_one_line():
    assert protocol.encode({"type": "ping"}) == b'{"type":"ping"}\n'
    with pytest.raises(ValueError):
        protocol.encode({"x": float("nan")})


# -- fuzz -------------------------------------------------------------------------------

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=20),
    lambda children: st.lists(children, max_size=4) | st.dictionaries(st.text(max_size=12), children, max_size=4),
    max_leaves=20,
)
joint_names = st.sampled_from(DESC.joint_names + ["nope", "", "index_mcp "])
commands = st.fixed_dictionaries(
    {"type": st.sampled_from(["command", "hello", "ping", "state", "x"]),
     "seq": st.one_of(st.integers(), st.text(max_size=3), st.none()),
     "version": st.one_of(st.just(1), st.integers(), st.none()),
     "joints": st.one_of(st.dictionaries(joint_names, json_values, max_size=5), json_values)},
)


def _check_reply(reply):
    assert reply["type"] in ("welcome", "state", "pong", "error")
    json.dumps(reply, allow_nan=False)  # every reply is valid, finite JSON
    if reply["type"] == "error":
        assert reply["code"] in ERROR_CODES
    if reply["type"] == "state":
        for k, v in reply["applied"].items():
            j = DESC.joint(k)
            assert j.min_deg <= v <= j.max_deg


@settings(max_examples=400, deadline=None)
@given(st.one_of(st.binary(max_size=300), commands.map(lambda d: json.dumps(d).encode()),
                 json_values.map(lambda v: json.dumps(v).encode())))
def test_fuzz_any_line_gets_exactly_one_well_formed_reply(line):
    s = _session()
    replies = s.handle(line)
    assert len(replies) == 1
    _check_reply(replies[0])
    # and the session still serves a good command afterwards
    _check_reply(_one(s, '{"type":"command","seq":1,"joints":{"ring_mcp":10}}'))


@settings(max_examples=200, deadline=None)
@given(st.lists(st.binary(max_size=80), max_size=12))
def test_fuzz_line_reader_never_loses_a_good_line(chunks):
    """Arbitrary byte chunks, then a good line: the good line comes out intact."""
    r = LineReader(max_line=64)
    for c in chunks:
        for item in r.feed(c):
            assert isinstance(item, (bytes, ProtocolError))
            if isinstance(item, bytes):
                assert b"\n" not in item and len(item) <= 64
    out = r.feed(b"\n" + b'{"type":"ping"}\n')
    assert out and out[-1] == b'{"type":"ping"}'


@settings(max_examples=300, deadline=None)
@given(st.text(max_size=200))
def test_fuzz_parse_raises_only_protocol_errors(text):
    try:
        msg = parse(text.encode("utf-8", "surrogatepass"))
    except ProtocolError as e:
        assert e.code in ERROR_CODES
    else:
        assert msg["type"] in ("hello", "command", "ping")
