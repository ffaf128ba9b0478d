"""Constructed hand-like images with known fingertip points (tests, and the benchmark before a renderer).

A palm ellipse, a forearm band and five finger capsules with round caps, drawn
with cv2 at 4x and area-downsampled (anti-aliased). A right hand, palm toward
the camera, fingers up: the thumb is on the image's right. A finger is a
capsule from its base to its tip centre, radius ``r``: the tip point of
DESIGN.md is the centre of the cap, which is what :func:`hand_image` returns.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

FINGERS = ("thumb", "index", "middle", "ring", "little")
SS = 4  # supersampling factor

# per finger: base offset from the palm centre in palm-radius units (u, v), direction (deg,
# 90 = up), length in palm radii, radius in palm radii
_LAYOUT = {
    "thumb": ((0.85, 0.25), 35.0, 1.25, 0.22),
    "index": ((0.55, -0.75), 82.0, 1.45, 0.19),
    "middle": ((0.15, -0.9), 92.0, 1.6, 0.19),
    "ring": ((-0.25, -0.85), 102.0, 1.5, 0.18),
    "little": ((-0.62, -0.65), 114.0, 1.15, 0.16),
}


def _capsule(img, a, b, r, val):
    # full-res pixel centre u lies at SS*u + (SS-1)/2 on the supersampled canvas
    a = np.asarray(a, float) * SS + 0.5 * (SS - 1)
    b = np.asarray(b, float) * SS + 0.5 * (SS - 1)
    r = r * SS
    cv2.circle(img, (int(round(b[0])), int(round(b[1]))), int(round(r)), val, -1)
    cv2.circle(img, (int(round(a[0])), int(round(a[1]))), int(round(r)), val, -1)
    d = b - a
    n = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-9) * r
    poly = np.array([a + n, b + n, b - n, a - n]).round().astype(np.int32)
    cv2.fillConvexPoly(img, poly, val)


def hand_image(size=(640, 480), palm=(320.0, 300.0), palm_r=50.0, angle_deg=0.0,
               flex: dict[str, float] | None = None, bg=20, fg=170, noise=0.0, rng=None,
               shade: bool = True):
    """Grey image (H, W) uint8 of a constructed open hand, and its truth points.

    ``palm``: palm centre (u, v) px; ``palm_r``: palm half-width px; ``angle_deg``:
    in-plane rotation (positive = counter-clockwise); ``flex``: finger -> fraction
    in [0, 1] by which the finger is shortened toward its base (a crude flexion).
    Returns (image, truth) with truth[name] = (u, v) px for the five fingertips,
    ``wrist``, and ``radius`` (finger name -> tip radius px).
    """
    w, h = size
    flex = flex or {}
    canvas = np.full((h * SS, w * SS), 0, np.uint8)
    rot = math.radians(angle_deg)
    cr, sr = math.cos(rot), math.sin(rot)

    def R(p):  # rotate an offset (u, v) by angle (image v down, so ccw = -angle in v)
        return np.array([cr * p[0] + sr * p[1], -sr * p[0] + cr * p[1]])

    pc = np.array(palm, float)
    wrist = pc + R((0.0, 1.05 * palm_r))
    arm_end = pc + R((0.0, 6.0 * palm_r))
    _capsule(canvas, wrist, arm_end, 0.62 * palm_r, 255)
    ax = (int(round(pc[0] * SS + 0.5 * (SS - 1))), int(round(pc[1] * SS + 0.5 * (SS - 1))))
    cv2.ellipse(canvas, ax, (int(palm_r * SS), int(1.1 * palm_r * SS)), -angle_deg, 0, 360, 255, -1)
    truth: dict = {"radius": {}}
    for name in FINGERS:
        (bu, bv), ang, length, rad = _LAYOUT[name]
        base = pc + R((bu * palm_r, bv * palm_r))
        a = math.radians(ang + angle_deg)
        d = np.array([math.cos(a), -math.sin(a)])
        L = length * palm_r * (1.0 - 0.75 * float(flex.get(name, 0.0)))
        tip = base + L * d
        _capsule(canvas, base, tip, rad * palm_r, 255)
        truth[name] = (float(tip[0]), float(tip[1]))
        truth["radius"][name] = rad * palm_r
    truth["wrist"] = (float(wrist[0]), float(wrist[1]))
    mask = cv2.resize(canvas, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
    img = bg + (fg - bg) * mask
    if shade:  # a gentle gradient so that the image is not piecewise flat
        yy, xx = np.mgrid[0:h, 0:w]
        img += mask * (10.0 * (xx / w - 0.5))
    if noise > 0:
        rng = rng if rng is not None else np.random.default_rng(0)
        img = img + rng.normal(0.0, noise, img.shape)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8), truth


def finger_image(size=(80, 80), tip=(40.0, 40.0), angle_deg=90.0, radius=10.0, bg=20, fg=170,
                 noise=0.0, rng=None):
    """One finger (a capsule reaching outside the image behind its tip) pointing along
    ``angle_deg``; the cap's centre is at ``tip`` (u, v) px. Grey uint8 (H, W)."""
    w, h = size
    canvas = np.zeros((h * SS, w * SS), np.uint8)
    a = math.radians(angle_deg)
    d = np.array([math.cos(a), -math.sin(a)])
    t = np.array(tip, float)
    _capsule(canvas, t - 3 * max(w, h) * d, t, radius, 255)
    mask = cv2.resize(canvas, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
    img = bg + (fg - bg) * mask
    if noise > 0:
        rng = rng if rng is not None else np.random.default_rng(0)
        img = img + rng.normal(0.0, noise, img.shape)
    return np.clip(img + 0.5, 0, 255).astype(np.uint8)
