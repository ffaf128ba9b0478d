"""`handmimic sim`: the simulator server of the robot hand (DESIGN.md contract 4 and 5).

A thin shell over :class:`handmimic.sim.server.SimServer`: parse the options,
serve until Ctrl-C (or SIGTERM), then stop cleanly and flush the recording.
"""

from __future__ import annotations

import os
import signal
import threading

import click

from handmimic.errors import HandmimicError


def parse_listen(value: str) -> tuple[str, int]:
    """``HOST:PORT`` (or ``PORT``) -> (host, port); the host defaults to 127.0.0.1."""
    host, _, port = value.rpartition(":")
    host = host.strip("[]") or "127.0.0.1"
    try:
        p = int(port)
    except ValueError:
        raise HandmimicError(f"--listen {value!r}: expected HOST:PORT, e.g. 127.0.0.1:7373") from None
    if not 0 <= p <= 65535:
        raise HandmimicError(f"--listen {value!r}: the port must be 0..65535")
    return host, p


def run(listen: str = "127.0.0.1:7373", headless: bool = False, token: str | None = None, record: str | None = None,
        robot: str = "disthand", watchdog: float | None = 0.5, on_watchdog: str = "hold",
        max_speed: float | None = 360.0, stop_event: threading.Event | None = None, echo=click.echo) -> dict:
    """Serve until ``stop_event`` is set (or Ctrl-C); returns the server's statistics."""
    from handmimic.sim.server import SimServer

    host, port = parse_listen(listen)
    srv = SimServer(robot=robot, host=host, port=port, token=token, headless=headless or not os.environ.get("DISPLAY"),
                    record=record, watchdog_s=watchdog, on_watchdog=on_watchdog, max_speed_deg_s=max_speed)
    stop_event = stop_event or threading.Event()
    bound = srv.start()
    mode = "headless" if srv.headless else "viewer"
    echo(f"handmimic sim: robot {srv.desc.name} ({len(srv.desc.joints)} joints), {mode}, "
         f"listening on tcp://{host}:{bound}{' (token required)' if token else ''}; Ctrl-C to stop")
    try:
        while not stop_event.wait(0.2):
            pass
    except KeyboardInterrupt:  # the normal way to stop a server: exit 0 once flushed
        pass
    finally:
        srv.stop()
        stats = dict(srv.stats)
        if record:
            stats["frames"] = srv.recording_frames
        echo(f"handmimic sim: stopped after {stats['connections']} connection(s), {stats['commands']} command(s)"
             + (f"; {stats['frames']} frame(s) written to {record}" if record else ""))
    return stats


@click.command("sim")
@click.option("--listen", default="127.0.0.1:7373", show_default=True, metavar="HOST:PORT",
              help="Where to listen. Keep 127.0.0.1 unless other machines must connect.")
@click.option("--headless", is_flag=True, help="No viewer window (always the case without a DISPLAY).")
@click.option("--token", default=None, help="Refuse clients whose hello does not carry this token.")
@click.option("--record", default=None, metavar="PATH", help="Record the scene: a video (.mp4) or a folder of PNGs.")
@click.option("--robot", default="disthand", show_default=True, help="Packaged robot name or robot YAML path.")
@click.option("--watchdog", default=0.5, show_default=True, type=float,
              help="Seconds without a command before the watchdog acts (0: off).")
@click.option("--on-watchdog", type=click.Choice(["hold", "open"]), default="hold", show_default=True,
              help="What the watchdog does: hold the last posture or open the hand.")
@click.option("--max-speed", default=360.0, show_default=True, type=float, help="Joint speed limit, deg/s (0: off).")
def command(listen, headless, token, record, robot, watchdog, on_watchdog, max_speed):
    """Simulate the robot hand in MuJoCo behind the wire protocol (docs/protocol.md)."""
    stop = threading.Event()
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, lambda *_: stop.set())
    run(listen, headless, token, record, robot, watchdog or None, on_watchdog, max_speed or None, stop_event=stop)
