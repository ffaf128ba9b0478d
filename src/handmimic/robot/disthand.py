"""Generator of the DIST-Hand-like robot hand MJCF (``data/robots/disthand.xml``).

The DIST-Hand (University of Genova, the hand of the paper, §1 and fig. 7) is an
anthropomorphic right hand with four fingers of four joints each: thumb, index,
middle and ring, 16 actuated joints, no wrist. This module writes a MuJoCo model
of a hand with that structure, human-sized links and position actuators. The
generated file is committed; ``python -m handmimic.robot.disthand`` rewrites it
and a test checks that the two agree.

Hand frame (the frame of body ``hand_base``; also the frame of the fingertip
mode's targets, see :mod:`handmimic.robot.fingertips`): origin at the wrist
point, x from the wrist toward the middle finger's root, z out of the palm (the
side the fingers close toward), y = z × x, toward the ring finger. Metres in the
MJCF, millimetres in every public API.

Joints per finger F in index, middle, ring: ``F_abd`` (positive toward the thumb),
``F_mcp``, ``F_pip``, ``F_dip`` (flexion, 0 = straight, positive closing). Thumb:
``thumb_rot`` (opposition: swings the thumb out of the palm plane in front of
the palm), ``thumb_abd``, ``thumb_mcp``, ``thumb_ip``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

DATA_DIR = Path(__file__).resolve().parents[1] / "data" / "robots"

# Link lengths in metres, base to tip: a human-sized hand (DIST-Hand is one).
PALM_LENGTH = 0.095  # wrist point to the knuckle line
PALM_HALF_WIDTH = 0.042
PALM_HALF_THICK = 0.012
FINGER_RADIUS = 0.0085
THUMB_RADIUS = 0.0095
FINGERS = {
    # name: (y of the root in the hand frame, (proximal, middle, distal) lengths)
    "index": (-0.027, (0.044, 0.026, 0.021)),
    "middle": (0.0, (0.047, 0.029, 0.022)),
    "ring": (0.027, (0.043, 0.026, 0.020)),
}
THUMB_BASE = (0.018, -0.030, 0.006)  # trapezio-metacarpal point, hand frame
THUMB_LENGTHS = (0.040, 0.033, 0.026)  # metacarpal, proximal, distal

# Joint ranges in degrees (the YAML description repeats them as safety limits).
FINGER_RANGES = {"abd": (-20, 20), "mcp": (-10, 90), "pip": (0, 100), "dip": (0, 85)}
THUMB_RANGES = {"rot": (0, 100), "abd": (-20, 45), "mcp": (-10, 80), "ip": (-10, 90)}

KP = 0.6  # N·m/rad, position servo stiffness
FORCE = 0.5  # N·m, servo torque limit (a few newtons at the fingertip)
DAMPING = 0.04
ARMATURE = 0.001


def _v(a) -> str:
    return " ".join(f"{x:.6g}" for x in a)


def _finger(name: str, y: float, lengths) -> str:
    lp, lm, ld = lengths
    r = FINGER_RADIUS
    lo = FINGER_RANGES
    # Flexion closes toward +z: rotation about -y maps +x to +z; abduction toward
    # the thumb (-y): rotation about -z maps +x to -y.
    return f"""
      <body name="{name}_proximal" pos="{_v((PALM_LENGTH, y, 0))}">
        <joint name="{name}_abd" axis="0 0 -1" range="{_v(lo['abd'])}"/>
        <joint name="{name}_mcp" axis="0 -1 0" range="{_v(lo['mcp'])}"/>
        <geom name="{name}_proximal" type="capsule" fromto="0 0 0 {lp:.6g} 0 0" size="{r}"/>
        <body name="{name}_middle" pos="{lp:.6g} 0 0">
          <joint name="{name}_pip" axis="0 -1 0" range="{_v(lo['pip'])}"/>
          <geom name="{name}_middle" type="capsule" fromto="0 0 0 {lm:.6g} 0 0" size="{r * 0.95:.6g}"/>
          <body name="{name}_distal" pos="{lm:.6g} 0 0">
            <joint name="{name}_dip" axis="0 -1 0" range="{_v(lo['dip'])}"/>
            <geom name="{name}_distal" type="capsule" fromto="0 0 0 {ld:.6g} 0 0" size="{r * 0.9:.6g}"/>
            <site name="{name}_tip" pos="{ld:.6g} 0 0" size="0.004" rgba="1 0.3 0.2 1"/>
          </body>
        </body>
      </body>"""


def _thumb() -> str:
    lm, lp, ld = THUMB_LENGTHS
    r = THUMB_RADIUS
    lo = THUMB_RANGES
    # Thumb frame: x along the thumb, pointing forward and out of the index side
    # of the palm; z is the pad side, in the palm plane toward the fingers, so
    # that flexion curls the thumb toward the fingertips. thumb_rot turns the
    # whole chain about the palm's long axis: the thumb swings in front of the
    # palm and its pad keeps facing the fingers (opposition).
    d = np.array([0.25, -1.0, 0.0])
    d /= np.linalg.norm(d)
    pad = np.array([-d[1], d[0], 0.0])  # in the palm plane, toward the fingers
    ydir = np.cross(pad, d)
    # The opposition axis is the palm's long axis (-x of the hand frame, so that a
    # positive angle swings the thumb toward the palm's front), in the thumb frame.
    R = np.stack([d, ydir, pad], axis=1)  # columns: thumb axes in the hand frame
    rot_axis = R.T @ np.array([-1.0, 0.0, 0.0])
    return f"""
      <body name="thumb_metacarpal" pos="{_v(THUMB_BASE)}" xyaxes="{_v(d)} {_v(ydir)}">
        <joint name="thumb_rot" axis="{_v(rot_axis)}" range="{_v(lo['rot'])}"/>
        <geom name="thumb_metacarpal" type="capsule" fromto="0 0 0 {lm:.6g} 0 0" size="{r * 1.1:.6g}"/>
        <body name="thumb_proximal" pos="{lm:.6g} 0 0">
          <joint name="thumb_abd" axis="0 0 -1" range="{_v(lo['abd'])}"/>
          <joint name="thumb_mcp" axis="0 -1 0" range="{_v(lo['mcp'])}"/>
          <geom name="thumb_proximal" type="capsule" fromto="0 0 0 {lp:.6g} 0 0" size="{r:.6g}"/>
          <body name="thumb_distal" pos="{lp:.6g} 0 0">
            <joint name="thumb_ip" axis="0 -1 0" range="{_v(lo['ip'])}"/>
            <geom name="thumb_distal" type="capsule" fromto="0 0 0 {ld:.6g} 0 0" size="{r * 0.92:.6g}"/>
            <site name="thumb_tip" pos="{ld:.6g} 0 0" size="0.004" rgba="1 0.3 0.2 1"/>
          </body>
        </body>
      </body>"""


JOINT_ORDER = ["thumb_rot", "thumb_abd", "thumb_mcp", "thumb_ip"] + [
    f"{f}_{j}" for f in FINGERS for j in ("abd", "mcp", "pip", "dip")
]


def joint_ranges() -> dict[str, tuple[float, float]]:
    """Joint name -> (min, max) in degrees, as written into the MJCF."""
    out = {f"thumb_{k}": v for k, v in THUMB_RANGES.items()}
    for f in FINGERS:
        out.update({f"{f}_{k}": v for k, v in FINGER_RANGES.items()})
    return out


def mjcf() -> str:
    """The robot hand as an MJCF string (a model of its own, hand at the origin)."""
    fingers = "".join(_finger(n, y, ls) for n, (y, ls) in FINGERS.items())
    acts = "\n".join(
        f'    <position name="{j}" joint="{j}" kp="{KP}" inheritrange="1" '
        f'forcelimited="true" forcerange="{-FORCE} {FORCE}"/>'
        for j in JOINT_ORDER
    )
    ph = PALM_LENGTH / 2
    return f"""<!-- Generated by handmimic.robot.disthand: a DIST-Hand-like right hand, 16 joints.
     Edit the generator, then run `python -m handmimic.robot.disthand`. -->
<mujoco model="disthand">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" cone="elliptic" impratio="10"/>
  <default>
    <joint damping="{DAMPING}" armature="{ARMATURE}" limited="true"/>
    <geom density="1100" friction="1.2 0.02 0.002" condim="4" rgba="0.78 0.8 0.84 1"
          solref="0.004 1" solimp="0.95 0.99 0.001"/>
    <site group="3"/>
  </default>
  <worldbody>
    <body name="hand_base">
      <geom name="palm" type="box" pos="{ph:.6g} 0 0" size="{ph:.6g} {PALM_HALF_WIDTH} {PALM_HALF_THICK}"/>
      <geom name="wrist" type="cylinder" pos="-0.01 0 0" euler="0 90 0" size="0.028 0.012" rgba="0.3 0.32 0.36 1"/>
      <site name="wrist_point" pos="0 0 0" size="0.004"/>{_thumb()}{fingers}
    </body>
  </worldbody>
  <contact>
    <exclude body1="hand_base" body2="thumb_metacarpal"/>
    <exclude body1="hand_base" body2="index_proximal"/>
    <exclude body1="hand_base" body2="middle_proximal"/>
    <exclude body1="hand_base" body2="ring_proximal"/>
  </contact>
  <actuator>
{acts}
  </actuator>
</mujoco>
"""


def write(path: Path | None = None) -> Path:
    """Write the MJCF to ``path`` (default: the packaged ``disthand.xml``)."""
    path = Path(path or DATA_DIR / "disthand.xml")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(mjcf())
    return path


if __name__ == "__main__":  # pragma: no cover
    print(write())
