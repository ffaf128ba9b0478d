"""The circular and semicircular fingertip templates of paper §3.2 (fig. 3c).

The paper correlates a 20x20 px square holding a circle of radius 10 px. A
semicircle template of orientation theta (deg; 0 = right, 90 = up in the
image, as in the paper) is drawn here as the silhouette of a finger pointing
along theta: the half disc of radius r on the theta side of the centre and the
finger's band of width 2r behind it. Its centre is therefore the centre of the
rounded end of the distal phalanx, which is where DESIGN.md puts the fingertip
point, and its peak response lands there. Templates are bright (1) on dark
(0), anti-aliased by 4x supersampling, float32, of odd side 2*half+1 so that
the centre is a pixel; ``margin_r`` adds a dark border of margin_r * r around
the shape (0 = the paper's bare square).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Template:
    image: np.ndarray  # float32, shape (2*half+1, 2*half+1), 1 = finger, 0 = background
    half: int  # the centre is pixel (half, half)
    angle_deg: float | None  # None for the circle; else the pointing direction (0 right, 90 up)

    @property
    def direction(self) -> np.ndarray:
        """Unit pointing vector (du, dv) in image coordinates (v down), shape (2,)."""
        a = math.radians(self.angle_deg or 0.0)
        return np.array([math.cos(a), -math.sin(a)])


def _grid(half: int, ss: int = 4) -> tuple[np.ndarray, np.ndarray]:
    n = 2 * half + 1
    s = (np.arange(n * ss) + 0.5) / ss - 0.5 - half  # sub-pixel centres, pixel centre at 0
    return np.meshgrid(s, s)  # x (u) and y (v) offsets from the centre, px


def _downsample(mask: np.ndarray, ss: int = 4) -> np.ndarray:
    n = mask.shape[0] // ss
    return mask.reshape(n, ss, n, ss).mean(axis=(1, 3)).astype(np.float32)


def template_half(radius: float, margin_r: float) -> int:
    return max(2, int(math.ceil(radius * (1.0 + margin_r) - 1e-6)))


def circle_template(radius: float, margin_r: float = 0.0) -> Template:
    """A bright disc of ``radius`` px on dark."""
    half = template_half(radius, margin_r)
    x, y = _grid(half)
    return Template(_downsample((x * x + y * y) <= radius * radius), half, None)


def semicircle_template(radius: float, angle_deg: float, margin_r: float = 0.0) -> Template:
    """A finger end pointing along ``angle_deg``: half disc of ``radius`` ahead, band of width 2r behind."""
    half = template_half(radius, margin_r)
    x, y = _grid(half)
    a = math.radians(angle_deg)
    du, dv = math.cos(a), -math.sin(a)
    along = x * du + y * dv
    across = -x * dv + y * du
    fg = ((along >= 0) & (x * x + y * y <= radius * radius)) | ((along < 0) & (np.abs(across) <= radius))
    return Template(_downsample(fg), half, float(angle_deg))


def template_bank(radius: float, n_orientations: int = 4, margin_r: float = 0.0) -> list[Template]:
    """The circle followed by ``n_orientations`` semicircles at 0, 360/n, ... deg (paper: 4)."""
    bank = [circle_template(radius, margin_r)]
    step = 360.0 / n_orientations
    bank += [semicircle_template(radius, k * step, margin_r) for k in range(n_orientations)]
    return bank
