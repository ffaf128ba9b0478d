"""One view's fingertip and wrist tracker (paper §3.1-3.2): the per-frame loop.

States: ``init`` until the open hand (fig. 2) has been seen, then
``tracking``; ``lost`` when no tip has had a gated candidate for
``max_missed`` frames, when a tip leaves the image, or when
``max_lost_tips`` tips are lost at once; from ``lost`` the open hand shown
again re-initialises (the paper asks the user to do just that, §5).

A single tip is lost (its point null, the state still ``tracking``) when it
coasted ``max_coast`` frames, sat off the hand mask ``off_hand_frames``
frames, or merged with another tip for ``merge_frames`` frames; it is looked
for again where the open hand had it, relative to the palm. While a tip is
lost (every ``reinit_check_every`` frames), and every ``open_check_every``
frames anyway, the open hand is looked for in the whole frame; found, and
disagreeing with the tracked tips, it restarts the tracker.

Per frame, while tracking:

1. every point's constant-velocity Kalman filter predicts (eq. 2-5,
   :mod:`handmimic.vision.kalman`; ``refined``: Q stretched along the axes of
   index..little);
2. a search window around each fingertip's prediction, its half-size
   ``window_sigma`` * sqrt(largest eigenvalue of S) + ``window_margin_r`` tip
   radii, clipped to [``window_min_r``, ``window_max_r``] radii;
3. the extraction of §3.2 in each window (:mod:`handmimic.vision.extract`);
4. data association of all windows' candidates with all predictions, gated
   on S, one candidate per finger at most (:mod:`handmimic.vision.associate`);
   (plus a direction gate and the fingers' angular order, so that no two swap);
5. each filter is corrected with its candidate, or coasts: it keeps its place
   relative to the palm, its velocity decays;
6. the wrist: the palm centre (the centroid of the hand mask's distance
   transform plateau near its prediction; ``refined`` on the dark background:
   where the set-up silhouette of the lower palm and wrist matches best,
   ``palm_match``) plus the palm-to-wrist offset of the set-up phase.

``refined`` also follows fingers folding over the palm (``fold_search``): the
tip curled down is the lowest dark rounded end on the finger's body below the
tracked point (``fold_band``), a lost finger's anywhere on its axis line over
the palm (``fold_lost_band``), not a dark end the open hand showed there
already (``fold_static_r``), moving on down while the finger still curls
(``fold_settle_r``); a tip passed by a fast one stays (``pass_check``). Those
marked in :class:`TrackerConfig` as dark-background refinements run on a wall
only with ``wall_refine``.

The thumb folding across the palm has a search of its own while its window lies on the hand
(``thumb_follow``, :mod:`handmimic.vision.thumb`, dark background): tracks of its cap outline.
On a colour wall the thumb lost there is looked for over the palm and its resting point
reported (``wall_thumb_fold``, :func:`handmimic.vision.thumb.wall_fold`).

The little finger is tracked too (its candidates would otherwise lure the
ring finger's filter) but is not reported and cannot cause a loss.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

from handmimic.vision import (thumb, thumb_refind, wall_fold, wall_identity, wall_model_place, wall_open_labels,
                              wall_place_opposed, wall_report_drop, wall_report_order, wall_report_thumb,
                              wall_report_wrist, wall_ring_bump, wall_thumb_hide, wall_thumb_low,
                              wall_thumb_peak)
from handmimic.vision import fastdist, fastmask, fold_still, still_skip
from handmimic.vision import outline_identity
from handmimic.vision import strip_identity
from handmimic.vision import fold_taken
from handmimic.vision import fold_rank
from handmimic.vision import strip_relabel
from handmimic.vision.associate import BIG, assign, gated_costs
from handmimic.vision.config import TrackerConfig
from handmimic.vision.extract import Candidate, Extractor
from handmimic.vision.handinit import FIVE, OpenHand, find_open_hand, hand_sense
from handmimic.vision.kalman import PointKalman
from handmimic.vision.segment import (Background, classify_background, feature_crop, feature_threshold, fill_outside,
                                      frame_scope, hand_mask)

__all__ = ["TrackerConfig", "FingertipTracker", "ViewResult", "POINTS", "TIPS"]

POINTS = ("thumb", "index", "middle", "ring", "wrist")  # the reported points (DESIGN.md)
TIPS = ("thumb", "index", "middle", "ring")
# the little finger is searched too, so that the ring finger's filter is not lured onto it
TRACKED = FIVE
FOLDING = ("index", "middle", "ring", "little")  # fingers that fold down their axis over the palm
Window = tuple[int, int, int, int]


@dataclass
class ViewResult:
    """What one view's tracker says about one frame (px, image coordinates of DESIGN.md)."""

    frame: int
    state: str  # "init" | "tracking" | "lost"
    points: dict[str, tuple[float, float] | None]  # thumb, index, middle, ring, wrist
    windows: dict[str, Window] = field(default_factory=dict)  # search windows (x0, y0, x1, y1), x1/y1 exclusive
    candidates: dict[str, list[Candidate]] = field(default_factory=dict)  # per window, for drawing
    measured: dict[str, bool] = field(default_factory=dict)  # True: corrected by a candidate this frame
    scale: float | None = None  # hand size: wrist to middle tip at set-up, px
    radius: float | None = None  # fingertip radius (template scale), px
    extra: dict[str, tuple[float, float] | None] = field(default_factory=dict)  # e.g. "little", "palm"


def _median(xs: list) -> float:
    """``float(np.median(xs))`` of a non-empty list of Python floats, without NumPy's overhead
    (speed2): numpy's mean of the middle one or two sorted values, summed from 0.0 in order and
    divided by their count (the same float); NumPy itself where a NaN is present."""
    if any(x != x for x in xs):
        return float(np.median(xs))
    s = sorted(xs)
    m = len(s) // 2
    if len(s) % 2:
        return (0.0 + s[m]) / 1
    return (0.0 + s[m - 1] + s[m]) / 2


def _mean_u8(m: np.ndarray) -> float:
    """``float(m.mean())`` of a 2-D uint8 array (speed2): its exact sum (cv2's integer sum, as
    NumPy's float64 sum of integers below 2**53 is exact) over its size, one correctly rounded
    division as NumPy's."""
    if m.dtype != np.uint8 or m.ndim != 2 or m.size == 0:
        return float(m.mean())
    return float(cv2.sumElems(m)[0]) / m.size


def _rot(d: np.ndarray, deg: float) -> np.ndarray:
    """``d`` (unit, image coords) turned by ``deg`` (positive: from +u toward +v)."""
    if not deg:
        return d
    a = math.radians(deg)
    c, s_ = math.cos(a), math.sin(a)
    return np.array([c * d[0] - s_ * d[1], s_ * d[0] + c * d[1]])


def _parabola(a: float, b: float, c: float) -> float:
    """Sub-sample offset of the peak of the parabola through (-1, a), (0, b), (1, c), in [-0.5, 0.5]."""
    den = a - 2.0 * b + c
    return float(np.clip(0.5 * (a - c) / den, -0.5, 0.5)) if den < 0 else 0.0


class FingertipTracker:
    """Tracks thumb, index, middle, ring tips and the wrist in one view.

    ``update(image)`` takes a grey (H, W) or BGR (H, W, 3) uint8 frame; colour
    only serves the segmentation on a wall (skin chroma), the paper's dark
    background needs grey alone.
    """

    def __init__(self, config: TrackerConfig | None = None):
        self.cfg = config or TrackerConfig()
        from handmimic.vision import fastgroup, fastmatch, fastrefine

        fastmatch.warm()  # the compiled kernels loaded now, not in the first frames (speed)
        fastrefine.warm()  # (the compiled refine, session 15)
        fastgroup.warm()  # (extract_crop's grouping, session 16)
        self.reset()

    # ---- state ----------------------------------------------------------------------------
    def reset(self) -> None:
        """Forget everything (background model included); the next frames initialise afresh."""
        self.state = "init"
        self.lost_reason = ""
        self.frame = -1
        self.bg: Background | None = None
        self.hand: OpenHand | None = None
        self.filters: dict[str, PointKalman] = {}
        self.missed: dict[str, int] = {}
        self.finger_lost: dict[str, bool] = {}
        self.dirs: dict[str, np.ndarray] = {}
        self.extractor: Extractor | None = None
        self._merge_count = 0
        self._last_open_check = -(10**9)
        self._confirm: list[OpenHand] = []
        self._wrist_offset = np.zeros(2)
        self._shape: tuple[int, int] | None = None
        self._reach: dict[str, float] = {}
        self._palm_tpl = None
        self._setup_image = None
        self._sense0: float | None = None  # the first open hand's chirality (wall_keep_sense)
        self._thumb_thin_at = -(10**9)  # the last frame wall_thumb_peak_thin withheld the thumb
        self._thin_first = self._thin_last = -(10**9)  # a thin-bump episode's first / last frame (_hide)
        self._far_restart = False  # (wall_thumb_peak_far_reseat) look for the open hand every frame

    @property
    def _more(self) -> bool:
        """Are the refinements measured on the dark background only used here (``palm_match``,
        ``fold_band``, ``fold_lost_band``, ``fold_min_contrast_frac``, ``fold_static_r``,
        ``fold_settle_r``, ``pass_check``, ``fold_open_guard``, ``fold_bright``): on the dark
        background, anywhere with ``wall_refine``, or on a colour wall segmented by saturation
        with ``wall_refine_sat``?"""
        if self.cfg.wall_refine_sat and self._sat_wall:
            return True  # a colour wall segmented by saturation: its outline is sharp enough (config.py)
        return self._more_dark

    @property
    def _sat_wall(self) -> bool:
        """``refined`` on a colour wall segmented by saturation (``wall_skin: sat``): where
        ``wall_refine_sat``, ``wall_thumb_fold`` and the ``wall_*_check_every`` keys act."""
        return (self.cfg.method == "refined" and self.bg is not None and self.bg.kind == "wall"
                and self.bg.skin == "sat")

    @property
    def _more_dark(self) -> bool:
        """``_more`` without the colour wall: ``fold_open_guard`` runs on the dark background (or
        with ``wall_refine``) only. On the real video (a colour wall, ``wall_skin: sat``) it kept
        open hands the tracker needed as restarts: order-swapped frames 25 -> 40 (frames 282-299),
        all four tips and no swap flagged 65.4 -> 63.0 % (bench_tracker --real, fold_bright on)."""
        return self.cfg.method == "refined" and (self.cfg.wall_refine or (self.bg is not None and self.bg.kind == "dark"))

    def _wall_thumb_on(self) -> bool:
        """Look for the lost thumb folded across the palm (``refined``, ``wall_thumb_fold``, on a
        colour wall segmented by saturation: :func:`handmimic.vision.thumb.wall_fold`)?"""
        return self.cfg.wall_thumb_fold and self._sat_wall

    def _wall_sense(self) -> float | None:
        """The chirality an open hand found again must have (``refined``, ``wall_keep_sense``, on
        a wall: the first open hand's), or None (step 4's gap rule decides)."""
        if (self.cfg.method == "refined" and self.cfg.wall_keep_sense and self.bg is not None
                and self.bg.kind == "wall"):
            return self._sense0
        return None

    def _check_periods(self) -> tuple[int, int]:
        """How often (frames) the open hand is looked for while a tip is lost, and anyway while
        tracking: ``reinit_check_every``, ``open_check_every``; on a colour wall segmented by
        saturation (``refined``) ``wall_reinit_check_every``, ``wall_open_check_every`` where
        set (non-zero)."""
        cfg = self.cfg
        if self._sat_wall:
            return (cfg.wall_reinit_check_every or cfg.reinit_check_every,
                    cfg.wall_open_check_every or cfg.open_check_every)
        return cfg.reinit_check_every, cfg.open_check_every

    def _still_image(self, image, pos, r) -> bool:
        """Whether the hand's part of ``image`` is unchanged (``still_coast_grey``).

        Only while some point goes unmeasured: the frame's 1/8 grey reduction (INTER_AREA) is
        compared, over the box of the tracked points plus 3 tip radii, with the reduction kept
        when the stillness began; a change beyond the threshold starts a new reference.
        """
        if all(self.missed[k] == 0 for k in self._names()):
            self._still_ref = None
            return False
        h, w = image.shape[:2]
        small = cv2.resize(image, (max(1, w // 8), max(1, h // 8)), interpolation=cv2.INTER_AREA)
        if small.ndim == 3:
            small = cv2.cvtColor(small, cv2.COLOR_BGR2GRAY)
        ref, self._still_ref = self._still_ref, small
        if ref is None or ref.shape != small.shape:
            return False
        pts = np.array([pos[k] for k in self._names() if not self.finger_lost.get(k)], float)
        lo = np.floor((pts.min(axis=0) - 3.0 * r) / 8.0).astype(int)
        hi = np.ceil((pts.max(axis=0) + 3.0 * r) / 8.0).astype(int) + 1
        x0, y0 = max(0, lo[0]), max(0, lo[1])
        x1, y1 = min(small.shape[1], hi[0]), min(small.shape[0], hi[1])
        if x1 <= x0 or y1 <= y0:
            return False
        d = cv2.absdiff(small[y0:y1, x0:x1], ref[y0:y1, x0:x1])
        if float(d.max()) <= self.cfg.still_coast_grey:
            self._still_ref = ref  # still: keep the stillness's first reduction (a slow drift adds up)
            return True
        return False

    def _names(self):
        return FIVE + ("wrist",)

    # ---- windows --------------------------------------------------------------------------
    def _window(self, centre: np.ndarray, S: np.ndarray, r: float) -> Window:
        cfg = self.cfg
        # the largest eigenvalue of the symmetric 2x2 S, in closed form
        lam = 0.5 * (S[0, 0] + S[1, 1]) + math.hypot(0.5 * (S[0, 0] - S[1, 1]), S[0, 1])
        half = cfg.window_sigma * math.sqrt(max(lam, 0.0)) + cfg.window_margin_r * r
        half = float(np.clip(half, cfg.window_min_r * r, cfg.window_max_r * r))
        h, w = self._shape
        x0 = int(max(0, math.floor(centre[0] - half)))
        y0 = int(max(0, math.floor(centre[1] - half)))
        x1 = int(min(w, math.ceil(centre[0] + half) + 1))
        y1 = int(min(h, math.ceil(centre[1] + half) + 1))
        return (x0, y0, max(x0, x1), max(y0, y1))

    def predicted_windows(self) -> dict[str, Window]:
        """Search windows of the next :meth:`update` (from eq. 2's prediction, state untouched).

        Empty unless tracking; keys thumb..ring (and little)."""
        if self.state != "tracking" or self.hand is None:
            return {}
        out = {}
        for name in FIVE:
            kf = self.filters[name].kf
            A, Q = kf.transitionMatrix, kf.processNoiseCov
            x = A @ kf.statePost
            P = A @ kf.errorCovPost @ A.T + Q
            H = kf.measurementMatrix
            S = (H @ P @ H.T + kf.measurementNoiseCov).astype(np.float64)
            out[name] = self._window(x[:2, 0].astype(np.float64), S, self.hand.radius)
        return out

    # ---- the frame loop -------------------------------------------------------------------
    def update(self, image: np.ndarray) -> ViewResult:
        """Process the next frame: grey (H, W) or BGR (H, W, 3) uint8."""
        with frame_scope(image):  # (one whole-frame saturation map for the wall path's crops: speed2)
            return self._update(image)

    def _update(self, image: np.ndarray) -> ViewResult:
        if image.dtype != np.uint8 or image.ndim not in (2, 3):
            raise ValueError("FingertipTracker.update wants a uint8 (H, W) or (H, W, 3) image")
        self.frame += 1
        if self._shape is not None and image.shape[:2] != self._shape:
            self.reset()
            self.frame = 0
        self._shape = image.shape[:2]
        if self.bg is None:
            # (the paper's method keeps the chroma segmentation on a wall: wall_skin is a refinement)
            skin = self.cfg.wall_skin if self.cfg.method == "refined" else "chroma"
            self.bg = classify_background(image, self.cfg.background, skin)
        if self.state != "tracking":
            return self._try_init(image)
        return self._track(image)

    def _empty(self) -> ViewResult:
        return ViewResult(self.frame, self.state, {k: None for k in POINTS},
                          scale=self.hand.scale if self.hand else None,
                          radius=self.hand.radius if self.hand else None)

    def _try_init(self, image) -> ViewResult:
        if self.frame % self.cfg.init_every:
            return self._empty()
        hand = find_open_hand(image, self.bg, self.cfg, sense=self._wall_sense())
        if hand is None:
            self._confirm = []
            return self._empty()
        if self._confirm:
            prev = self._confirm[-1]
            moved = max(math.hypot(*(hand.tips[k] - prev.tips[k])) for k in TIPS)
            if moved > 3.0 * hand.radius:
                self._confirm = []
        self._confirm.append(hand)
        if len(self._confirm) < self.cfg.init_confirm:
            return self._empty()
        return self._started(hand, image)

    def _started(self, hand: OpenHand, image=None, keep_reference: bool = False) -> ViewResult:
        self._start(hand)
        self._palm_tpl = self._palm_template(image) if image is not None else None
        if not (keep_reference and self._setup_image is not None):
            # the open hand: what the palm looks like with no finger over it
            self._setup_image, self._setup_palm = image, hand.palm_centre.copy()
        if outline_identity.active(self):  # the open hand's valleys between fingers
            outline_identity.note_open(self, image, keep_reference)
        if strip_identity.active(self):  # each finger's base on the palm (strip_identity.py)
            strip_identity.note_open(self, image, keep_reference)
        elif strip_relabel.active(self, merge=True):  # the same bases, to re-label held fingers (strip_relabel.py)
            strip_relabel.note_open(self, image, keep_reference)
        res = self._empty()
        res.points = {k: (tuple(map(float, hand.tips[k])) if k != "wrist" else tuple(map(float, hand.wrist)))
                      for k in POINTS}
        res.measured = {k: True for k in POINTS}
        res.extra = {"little": tuple(map(float, hand.tips["little"])), "palm": tuple(map(float, hand.palm_centre))}
        return res

    def _start(self, hand: OpenHand) -> None:
        cfg = self.cfg
        self.hand = hand
        self._far_restart = False
        self.extractor = Extractor(cfg, hand.radius, hand.polarity)
        self.extractor.min_contrast = max(6.0, cfg.min_contrast_frac * hand.contrast)
        self.extractor.retry_ok = not cfg.refine_back_retry_open  # (refine's back-section retry)
        self._fthr = feature_threshold(self.bg)
        self.filters = {}
        for name in self._names():
            kf = PointKalman(cfg.dt, cfg.q_pos, cfg.q_vel, cfg.r_meas,
                             q_acc=cfg.q_acc if cfg.motion_model == "ca" else None)
            kf.init(hand.wrist if name == "wrist" else hand.tips[name])
            if name in ("index", "middle", "ring", "little") and cfg.axis_gain != 1.0:
                kf.set_axis_noise(hand.directions[name], cfg.axis_gain)
            self.filters[name] = kf
        self.missed = {k: 0 for k in self._names()}
        self._still_missed = {k: 0 for k in self._names()}  # of missed, the frames on a still image
        self._still_ref = None  # the grey reduction at the start of the stillness (_still_image)
        self._off_hand = {k: 0 for k in FIVE}
        self.finger_lost = {k: False for k in FIVE}
        self.dirs = {k: hand.directions[k].copy() for k in FIVE}
        self.folded = {k: False for k in FIVE}  # tracked as a tip folded over the palm
        self._folded_at: dict[str, int] = {}  # the frame each was found folded
        self._turn_est = 0.0  # the hand's last measured in-plane turn, deg
        # each finger's open-hand reach along its axis from the palm centre, in palm radii: the
        # longest since the reset (an open-hand restart may see a finger already half folded)
        for k in FIVE:
            rk = float((hand.tips[k] - hand.palm_centre) @ hand.directions[k]) / hand.palm_radius
            self._reach[k] = max(self._reach.get(k, 0.0), rk)
        self._fold_seen = {k: None for k in FIVE}
        self._fold_pending: dict = {}  # name -> (frame, Candidate): an unconfirmed fold end (fold_agree)
        self._unfold_seen = {k: 0 for k in FIVE}
        self.spin = {k: 0.0 for k in FIVE}  # deg/frame: a folding finger's tip turns steadily
        self._fall: dict[str, float] = {}  # px/frame down its axis when last measured (_note_fall)
        self._fold_idle: dict = {}  # name -> ((folded, lost, settle), fruitless searches in a row) (_fold_search)
        self._seam_held: dict[str, bool] = {}  # folded tips last found above a seam (fold_seam_hold)
        self._settle_bright: dict[str, int] = {}  # name -> frame a settle search last took a bright end (fold_cross_pend_dark)
        self._wrist_offset = hand.wrist - hand.palm_centre
        self._order_sign = hand_sense(hand.tips["thumb"], hand.tips["little"], hand.palm_centre)
        if self._sense0 is None:
            self._sense0 = self._order_sign
        self._merge_count = 0
        self._confirm = []
        self._last_open_check = self.frame
        self.state = "tracking"

    def _lose(self, why: str = "") -> ViewResult:
        self.state = "lost"
        self.lost_reason = why
        self._confirm = []
        return self._empty()

    def _track(self, image) -> ViewResult:
        cfg = self.cfg
        since = self.frame - self._last_open_check
        some_lost = any(self.finger_lost[k] for k in TIPS)
        reinit_every, open_every = self._check_periods()
        if (some_lost and since >= reinit_every) or (open_every and since >= open_every) or self._far_restart:
            # an open hand shown again restarts everything (§5), as from `lost`: at once when a tip
            # is lost, and now and then anyway, when its tips disagree with the tracked ones (a
            # filter that slid onto another finger)
            self._last_open_check = self.frame
            hand = find_open_hand(image, self.bg, cfg, sense=self._wall_sense())
            if hand is not None and cfg.fold_on and not some_lost and any(
                    (self.folded[k] or (cfg.fold_open_guard and self._more_dark))
                    and float((hand.tips[k] - hand.palm_centre) @ hand.directions[k])
                    / hand.palm_radius < cfg.fold_zone * self._reach[k] for k in FOLDING):
                # a folded finger's knuckle passed for its tip: not an open hand (fold_open_guard:
                # nor one whose finger is only folding, e.g. mid-fold, its middle phalanx's end)
                hand = None
            if hand is not None:
                pos = {k: self.filters[k].position for k in TIPS}
                off = max(math.hypot(*(hand.tips[k] - pos[k])) for k in TIPS)
                if some_lost or off > 1.5 * hand.radius or self._far_restart:
                    # (the open-hand frame of the first start stays the reference of the palm's
                    # own features: here a finger may still be half folded)
                    return self._started(hand, image, keep_reference=True)
        res = self._track_points(image)
        if cfg.wall_lose_off_image_r > 0 and self._sat_wall and self.state == "tracking":
            # (colour wall) a wrist filter carried off the image: the hand is edge-on or gone
            # and every point hangs on it; start again from an open hand (config.py)
            h, w = image.shape[:2]
            x, y = self.filters["wrist"].position
            m = cfg.wall_lose_off_image_r * self.hand.palm_radius
            if x < -m or y < -m or x > w - 1 + m or y > h - 1 + m:
                return self._lose("the wrist left the image")
        return res

    def _track_points(self, image) -> ViewResult:
        cfg, hand, ex = self.cfg, self.hand, self.extractor
        r = hand.radius
        # 1-2: predictions and windows
        preds, Ss, windows, vel = {}, {}, {}, {}
        for name in self._names():
            vel[name] = self.filters[name].kf.statePost[2:4, 0].astype(np.float64)
            preds[name] = self.filters[name].predict()
            Ss[name] = self.filters[name].innovation_cov()
        palm_pred = preds["wrist"] - self._wrist_offset
        if cfg.fold_coast_band or cfg.axis_check_r:
            self._note_fall(vel)
        turn = self._hand_turn(preds, palm_pred) if (cfg.fold_on or any(self.finger_lost[k] for k in TRACKED)) else None
        if turn is not None:
            self._turn_est = turn
        for name in TRACKED:
            if self.finger_lost[name]:
                if turn is None:  # too few extended fingers to place it: wait (or for the open hand)
                    windows[name] = (0, 0, 0, 0)
                    continue
                # a finger lost on its own is looked for where the open hand had it (§5), turned
                # with the hand
                preds[name] = palm_pred + _rot(hand.tips[name] - hand.palm_centre, turn)
                half = cfg.window_max_r * r / cfg.window_sigma
                Ss[name] = np.diag([half**2, half**2])
                self.dirs[name] = _rot(hand.directions[name], turn)
                self.spin[name] = 0.0
                self.folded[name] = False
            windows[name] = self._window(preds[name], Ss[name], r)
        # 3: extraction in every window
        per_window: dict[str, list[Candidate]] = {}
        thumb_fill = None
        pool: list[Candidate] = []
        for name in TRACKED:
            win = windows[name]
            if win[2] - win[0] < 4 or win[3] - win[1] < 4:
                per_window[name] = []
                continue
            crop = feature_crop(image, self.bg, win)
            if self.folded[name]:
                # a folded tip: its dark rounded end on the hand; the finger's bright segments
                # above it end in shading edges that pass for tips in the plain extraction
                cands = still_skip.window_tips(self, image, crop, win, -_rot(hand.directions[name], self._turn_est),
                                               name)  # (still_reuse_grey)
            else:
                cands = ex.extract_crop(crop, (win[0], win[1]))
                if cfg.coast_rescan_r > 0 and cfg.method == "refined" and self._more_dark:
                    self._coast_rescan(image, name, preds[name], cands)
            on_hand = fastmask.fill_fraction(crop, self._fthr)  # (count_nonzero(crop > t) / size: speed19)
            if name == "thumb":
                thumb_fill = on_hand  # (thumb.follow: is the thumb's window on the hand?)
            if self.folded[name]:
                pass
            elif cfg.folded_search and on_hand > cfg.folded_fill:
                # a window mostly on the hand: the tip may be folded over the palm, darker than it
                cands += ex.extract_crop(crop, (win[0], win[1]), invert=True)
            if (name == "thumb" and cfg.thumb_rim_on and self.bg.kind == "dark" and on_hand > cfg.thumb_rim_fill
                    and not (cfg.thumb_rim_follow_skip and cfg.thumb_follow_on and not self.finger_lost["thumb"])):
                # the thumb over the palm: its tip cap is marked only by its dark rim
                m = fastmask.hand_mask_bool(image, self.bg, win, hand.polarity) if cfg.thumb_rim_mask else None
                up = _rot(hand.directions["middle"], self._turn_est)
                bh = self._black_hat(crop) if cfg.thumb_rim_side_frac > 0 else None
                for c in ex.rim_tips(crop, (win[0], win[1]), cfg.thumb_rim_score, mask=m):
                    if float((c.uv - palm_pred) @ up) > cfg.thumb_rim_reach * hand.palm_radius:
                        continue  # above the palm: the fingers' own rims, not the thumb lying on it
                    if bh is not None and self._rim_side(bh, win, c) < cfg.thumb_rim_side_frac * hand.contrast:
                        continue  # no outline of the thumb's body behind the cap: a rim of the palm
                    c.direction = _rot(self.dirs[name], self.spin[name])
                    c.count = max([q.count for q in cands] + [c.count])
                    cands.append(c)
            per_window[name] = cands
            cands = [c for c in cands if c.edge_found]  # no fall to a background: not a tip
            per_window[name] = cands
            for c in cands:  # windows overlap: one candidate seen twice counts once, the copy
                # farther inside its window kept (near a border its cross-sections are cut)
                c.inset = min(c.uv[0] - win[0], win[2] - 1 - c.uv[0], c.uv[1] - win[1], win[3] - 1 - c.uv[1])
                dup = next((i for i, q in enumerate(pool) if fastdist.dist(c.uv, q.uv) <= 0.5 * r), None)
                if dup is None:
                    pool.append(c)
                elif c.inset > pool[dup].inset:
                    pool[dup] = c
        # 4: data association
        measured = {k: False for k in self._names()}
        proposals: dict[str, Candidate] = {}
        if pool:
            P = np.array([preds[k] for k in TRACKED])
            S = np.array([Ss[k] for k in TRACKED])
            C = np.array([c.uv for c in pool])
            D = np.array([_rot(self.dirs[k], self.spin[k]) for k in TRACKED])  # the direction predicted
            Cd = np.array([c.direction for c in pool])
            cnt = np.array([c.count for c in pool], float)
            cosd = D @ Cd.T
            strength = np.array([c.strength for c in pool])
            extra = cfg.direction_weight * (1.0 - cosd) + 0.5 * (cnt.max() - cnt)[None, :]
            cost = gated_costs(P, S, C, cfg.gate_chi2, cfg.gate_max_r * r, extra)
            # a clearly oriented candidate pointing against the finger is another part of the
            # hand (e.g. the knuckle of a folded finger), not its tip
            against = (cosd < math.cos(math.radians(cfg.gate_direction_deg))) & (strength[None, :] > 0.3)
            cost[against] = BIG
            rim = np.array([c.rim for c in pool])
            cost[1:, rim] = BIG  # a rim candidate is the thumb's (TRACKED[0]) or none
            # ... and near its prediction: the palm's other rims (finger bases, creases) lie all round
            far_rim = rim & (np.linalg.norm(C - P[0][None, :], axis=1) > cfg.thumb_rim_gate_r * r)
            cost[0, far_rim] = BIG
            if wall_identity.active(self):  # a lost finger takes no tip another filter holds
                wall_identity.clear_lost(self, image, cost, TRACKED, C, preds)
            if cfg.order_home_clear and cfg.order_home_r > 0 and self._more_dark:
                self._home_clear(cost, C, preds, palm_pred)
            if outline_identity.active(self):  # a lost finger takes no tip outside its sector
                outline_identity.clear_lost(self, image, cost, TRACKED, C, palm_pred, Cd)
            if strip_identity.active(self):  # a lost finger takes no tip of another finger's strip
                strip_identity.clear_lost(self, image, cost, TRACKED, C, palm_pred, preds)
            proposals = {TRACKED[fi]: pool[ci] for fi, ci in assign(cost).items()}
            if cfg.refine_back_retry_open and cfg.refine_back_retry_r > 0:
                for k, c in proposals.items():  # the back-section retry only for an extended finger
                    ex.retry_ok = (k != "little" and not self.folded.get(k) and k in self._reach and float(
                        (c.uv - palm_pred) @ _rot(hand.directions[k], self._turn_est)) / hand.palm_radius
                        >= cfg.fold_zone * self._reach[k])
                    ex.refine(c)
                ex.retry_ok = False
            else:
                for c in proposals.values():
                    ex.refine(c)
        if cfg.pass_check_on and self._more:
            # speeds relative to the palm: the whole hand moving is no finger passing another
            speeds = {k: float(fastdist.dist(vel[k], vel["wrist"])) for k in TRACKED}
            self._passers_by(proposals, preds, speeds)
        if cfg.axis_check_r > 0 and cfg.fold_on and self._more_dark:
            self._axis_check(proposals, palm_pred)
        if cfg.thumb_follow_on and self.bg.kind == "dark":
            thumb.follow(self, image, preds, vel, palm_pred, proposals, thumb_fill, per_window.get("thumb"))
        folding: dict[str, Candidate] = {}
        for name in [k for k in proposals if self.folded.get(k)]:
            # a folded tip rests on the palm: a candidate far from it is another part of the hand
            if math.hypot(*(proposals[name].uv - preds[name])) > cfg.fold_gate_r * r:
                proposals.pop(name)
        unfolding: dict[str, Candidate] = {}
        if cfg.fold_on and fold_rank.active(self):  # (vision/fold_rank.py) the view's fold ends assigned jointly
            fold_rank.prepare(self, image, preds, palm_pred, windows)
        if cfg.fold_on:
            for name in FOLDING:
                if self.folded[name]:
                    c = self._unfold_candidate(image, name, palm_pred)
                    if c is not None:
                        unfolding[name] = c
                    elif (cfg.fold_settle_r > 0 and self._more
                          and (not cfg.fold_settle_frames
                               or self.frame - self._folded_at.get(name, -10**9) <= cfg.fold_settle_frames)):
                        # still curling: the tip found folded too early (mid-fold) moves on down
                        c = still_skip.search(self, image, name, preds[name], palm_pred, settle=True)  # (still_skip_grey)
                        if c is not None:
                            folding[name] = c
                            if getattr(c, "bright", False):
                                self._settle_bright[name] = self.frame
                    continue
                if self.finger_lost[name] and windows[name][2] <= windows[name][0]:
                    continue
                c = still_skip.search(self, image, name, preds[name], palm_pred,  # (still_skip_grey)
                                      self.finger_lost[name] or self._coasting(name))
                if c is not None:
                    folding[name] = c
            if wall_identity.active(self):
                wall_identity.clear_found(self, folding, preds)
            for name, c in folding.items():
                # the folded tip replaces whatever the finger's window gave (the knuckle rising
                # behind it); a candidate it took from another finger's window is that one's no more
                for k in [k for k, q in proposals.items() if k != name and math.hypot(*(q.uv - c.uv)) < r]:
                    proposals.pop(k)
                proposals[name] = c
            for name, c in unfolding.items():
                # a folded finger stretched out again: its tip is back where the open hand had it
                for k in [k for k, q in proposals.items() if k != name and math.hypot(*(q.uv - c.uv)) < r]:
                    proposals.pop(k)
                proposals[name] = c
                folding[name] = c
        # 6 (first, as coasting fingers follow the palm): the wrist, from the palm centre
        palm_prev = self.filters["wrist"].position - self._wrist_offset
        palm = None
        if cfg.palm_match_on and self._more and self._palm_tpl is not None:
            palm = self._match_palm(image, preds["wrist"] - self._wrist_offset)
        if palm is None:
            palm = self._measure_palm(image, preds["wrist"] - self._wrist_offset)
        if palm is not None:
            self.filters["wrist"].correct(palm + self._wrist_offset)
            measured["wrist"] = True
        palm_now = self.filters["wrist"].position - self._wrist_offset
        if cfg.order_check and proposals:
            self._order_folds = set(folding) - set(unfolding)  # (order_skip_folds)
            self._check_order(proposals, preds, palm_now)
        # 5: correct, or coast
        for name in FIVE:
            c = proposals.get(name)
            kf = self.filters[name]
            if c is not None and (self.finger_lost.get(name) or name in folding):
                # (re-)acquired, or the tip found folded: the filter starts again there
                if self.finger_lost.get(name):
                    wall_identity.note_reacquired(self, name)
                if not self.folded[name]:
                    self._folded_at[name] = self.frame
                self.folded[name] = name in folding and name not in unfolding
                # a folded tip rests on the palm and its shaded end is found less sharply: trust
                # each measurement less (a steadier point for the stereo match)
                rm = cfg.fold_r_meas if self.folded[name] else cfg.r_meas
                kf.kf.measurementNoiseCov = np.diag([rm**2, rm**2]).astype(np.float32)
                kf.init(c.uv, r_std=cfg.r_meas)
                self.finger_lost[name] = False
                self._off_hand[name] = 0
                self.dirs[name] = c.direction.copy()
                self.spin[name] = 0.0
                measured[name] = True
            elif c is not None and self.folded.get(name):
                # a folded tip rests on the palm, and its shaded cap is placed a few px apart from
                # frame to frame: a running mean of the measurements, no velocity
                st = kf.kf.statePost
                a = cfg.fold_smooth
                st[:2, 0] = ((1.0 - a) * st[:2, 0] + a * c.uv).astype(np.float32)
                st[2:, 0] = 0.0
                kf.kf.statePost = st
                measured[name] = True
            elif c is not None:
                kf.correct(c.uv)
                self._turn(name, c.direction if c.strength > 0.3 else None)
                measured[name] = True
            elif self.folded.get(name):
                pass  # a folded tip without a candidate stays where it was (the palm centre wanders)
            else:
                # coast: last position + the palm's motion + a decayed velocity
                st = kf.kf.statePost
                v = st[2:4, 0].copy()
                st[:2, 0] += (palm_now - palm_prev).astype(np.float32) - (1.0 - cfg.coast_velocity_decay) * v
                st[2:, 0] *= cfg.coast_velocity_decay
                kf.kf.statePost = st
                self._turn(name, None)
        for k in self._names():
            self.missed[k] = 0 if measured[k] else self.missed[k] + 1
        pos = {k: self.filters[k].position for k in self._names()}
        still = self._still_image(image, pos, r) if cfg.still_coast_grey > 0 else False
        for k in self._names():
            self._still_missed[k] = 0 if measured[k] else self._still_missed.get(k, 0) + still
        # the frames a point went unmeasured on a changing image (still_coast_grey)
        missed = {k: self.missed[k] - self._still_missed[k] for k in self._names()}
        # loss detection
        h, w = self._shape
        if all(missed[k] > cfg.max_missed for k in TIPS) or missed["wrist"] > cfg.max_missed:
            return self._lose("no candidate for any tip, or no palm")
        if any(not (-r <= pos[k][0] < w + r and -r <= pos[k][1] < h + r) for k in TIPS):
            return self._lose("a tip left the image")
        for k in TRACKED:
            if self.finger_lost[k]:
                continue
            self._off_hand[k] = 0 if self._on_hand(image, pos[k], r) else self._off_hand[k] + 1
            if (missed[k] > cfg.max_coast or self._off_hand[k] >= cfg.off_hand_frames
                    or (self.folded[k] and missed[k] > cfg.fold_coast)):
                self.finger_lost[k] = True  # this finger only; the others go on
                self.folded[k] = False
        lost_tips = [k for k in TIPS if self.finger_lost[k]]
        if len(lost_tips) >= cfg.max_lost_tips:
            return self._lose("tips lost: " + ",".join(lost_tips))
        pairs = [(a, b) for i, a in enumerate(TIPS) for b in TIPS[i + 1:]
                 if not (self.finger_lost[a] or self.finger_lost[b])
                 and fastdist.dist(pos[a], pos[b]) < cfg.merge_dist_r * r]
        self._merge_count = self._merge_count + 1 if pairs else 0
        if self._merge_count >= cfg.merge_frames:
            # two filters on one fingertip: the one that has gone longer without a candidate of its
            # own (the thumb wins ties: it is the finger the others pinch) is the one that slid
            a, b = pairs[0]
            drop = b if (self.missed[b], a == "thumb") >= (self.missed[a], b == "thumb") else a
            if cfg.merge_axis_r > 0 and cfg.method == "refined":
                drop = self._merge_axis_drop(a, b, drop, pos, palm_now)
            drop = wall_identity.merge_drop(self, a, b, drop)
            if cfg.wall_strip_merge and strip_relabel.active(self, merge=True):  # (strip_relabel.py)
                drop = strip_relabel.merge_drop(self, image, a, b, drop, palm_now)
            self.finger_lost[drop] = True
            self._merge_count = 0
            lost_tips = [k for k in TIPS if self.finger_lost[k]]
            if len(lost_tips) >= cfg.max_lost_tips:
                return self._lose("tips lost: " + ",".join(lost_tips))
        if self.cfg.wall_little_merge and wall_identity.little_merge(self, pos):
            lost_tips = [k for k in TIPS if self.finger_lost[k]]  # a tip on the little's (wall_identity.py)
            if len(lost_tips) >= cfg.max_lost_tips:
                return self._lose("tips lost: " + ",".join(lost_tips))
        if outline_identity.active(self) and outline_identity.check_held(self, image, pos, palm_now):
            lost_tips = [k for k in TIPS if self.finger_lost[k]]  # a tip outside its sector
            if len(lost_tips) >= cfg.max_lost_tips:
                return self._lose("tips lost: " + ",".join(lost_tips))
        if strip_relabel.active(self) and strip_relabel.apply(self, image, palm_now):
            pos = {k: self.filters[k].position for k in self._names()}  # filters changed hands
            lost_tips = [k for k in TIPS if self.finger_lost[k]]
            if len(lost_tips) >= cfg.max_lost_tips:
                return self._lose("tips lost: " + ",".join(lost_tips))
        if cfg.thumb_refind and cfg.method == "refined" and self.bg.kind == "dark" and "thumb" in pos:
            thumb_refind.apply(self, image, pos, palm_now)  # (thumb_refind: the cap after an occluder)
        res = ViewResult(self.frame, "tracking",
                         {k: None if self.finger_lost.get(k) else (float(pos[k][0]), float(pos[k][1])) for k in POINTS},
                         windows=windows, candidates=per_window, measured={k: measured[k] for k in POINTS},
                         scale=hand.scale, radius=r)
        if self._wall_thumb_on():
            held = thumb.wall_fold(self, image, palm_now)
            if held is not None:  # the lost thumb folded across the palm (wall_thumb_fold)
                res.points["thumb"] = held
        if self.cfg.wall_finger_fold and self._sat_wall and any(self.finger_lost[k] for k in ("index", "middle", "ring")):
            shown = {k: np.asarray(res.points[k], float) for k in TIPS if res.points.get(k) is not None}
            if not self.finger_lost["little"]:
                shown["little"] = pos["little"]
            for k, p in wall_fold.knuckles(self, image, palm_now, shown).items():
                res.points[k] = p  # a lost folded finger's knuckle (wall_finger_fold; its filter stays lost)
        if self.cfg.wall_open_labels and self._sat_wall and self.cfg.method == "refined":
            shown = {k: np.asarray(res.points[k], float) for k in TIPS if res.points.get(k) is not None}
            if not self.finger_lost["little"]:
                shown["little"] = pos["little"]
            put = wall_open_labels.relabel(self, image, palm_now, pos["wrist"], shown)
            if put is not None:  # five extended tips in order name the fingers (wall_open_labels)
                res.points.update(put)
        peak_thumb, thumb_low, thumb_thin, thumb_far = None, False, False, False
        place_palm, place_wrist = palm_now, pos["wrist"]
        if self.cfg.wall_thumb_peak and self._sat_wall and self.cfg.method == "refined":
            shown = {k: np.asarray(res.points[k], float) for k in TIPS if res.points.get(k) is not None}
            if not self.finger_lost["little"]:
                shown["little"] = pos["little"]
            peak_thumb = wall_thumb_peak.thumb_peak(self, image, palm_now, pos["wrist"], shown)
            if peak_thumb is None and cfg.wall_thumb_peak_low_r > 0:
                low = wall_thumb_low.thumb_peak_low(self, image, palm_now, pos["wrist"], shown)
                if low is not None:  # (wall_thumb_low: the bump seen from a palm centre nearer the wrist)
                    peak_thumb, place_palm, place_wrist = low
                    thumb_low = True
            if peak_thumb is not None:  # the thumb at its own bump of the outline (wall_thumb_peak)
                res.points["thumb"] = peak_thumb
                if cfg.wall_thumb_peak_thin > 0 and wall_thumb_peak.thin_to_index(self, image, res.points, peak_thumb):
                    peak_thumb, thumb_thin = None, True  # a thin bump: the index's, the thumb hidden (_thin)
                    self._thumb_thin_at = self.frame
                elif cfg.wall_thumb_peak_far_r > 0 and wall_thumb_peak.far_from_filter(
                        self, image, res.points, peak_thumb, palm_now):
                    thumb_far = True  # the thumb's filter on a long finger: index..ring withheld (_far_r)
                    if cfg.wall_thumb_peak_far_reseat:
                        # (_far_reseat) the thumb's filter moved onto its bump, and the open hand
                        # looked for every frame until a restart
                        self.filters["thumb"].init(np.asarray(peak_thumb, float))
                        self._far_restart = True
            elif (cfg.wall_thumb_peak_thin > 0 and cfg.wall_thumb_peak_thin_hold > 0
                  and 0 < self.frame - self._thumb_thin_at <= cfg.wall_thumb_peak_thin_hold):
                res.points["thumb"], thumb_thin = None, True  # still hidden: no wide bump since (_thin_hold)
        dropped_coinc = []
        if cfg.wall_report_coincide != "off" and self._sat_wall and cfg.method == "refined":
            dropped_coinc = wall_report_drop.drop_coincident(self, res.points, pos, palm_now)  # (wall_report_coincide)
        if cfg.wall_report_off_hand_r > 0 and self._sat_wall and cfg.method == "refined":
            wall_report_drop.drop_off_hand(self, image, res.points, pos, measured)  # (wall_report_off_hand_r)
        dropped_meas = {}
        if cfg.wall_report_meas_off_hand_r > 0 and self._sat_wall and cfg.method == "refined":
            before = dict(res.points)
            dropped_meas = {k: before[k] for k in wall_report_drop.drop_measured_off_hand(  # (_meas_off_hand_r)
                self, image, res.points, pos, measured)}
        if cfg.wall_report_wrist_side_r > 0 and self._sat_wall and cfg.method == "refined":
            dropped_wrist = wall_report_wrist.drop_wrist_side(self, res.points, palm_now, pos["wrist"])  # (_side_r)
        else:
            dropped_wrist = {}
        dropped_order = []
        if cfg.wall_report_off_order_r > 0 and self._sat_wall and cfg.method == "refined":
            dropped_order = wall_report_order.drop_off_order(  # (wall_report_off_order_r)
                self, image, res.points, pos, palm_now, None if self.finger_lost["little"] else pos["little"], pos["wrist"])
        dropped_thumb = {}
        if cfg.wall_report_on_thumb_r > 0 and self._sat_wall and cfg.method == "refined":
            dropped_thumb = wall_report_thumb.drop_on_thumb(  # (wall_report_on_thumb_r)
                self, image, res.points, palm_now, pos["wrist"], None if self.finger_lost["little"] else pos["little"])
        if self.cfg.wall_model_place and self._sat_wall and self.cfg.method == "refined" and not (thumb_thin or thumb_far) and any(
                res.points.get(k) is None for k in TIPS):
            shown = {k: np.asarray(res.points[k], float) for k in TIPS if res.points.get(k) is not None}
            if not self.finger_lost["little"]:
                shown["little"] = pos["little"]
            free = ()
            if cfg.wall_model_place_opposed and not cfg.wall_model_place_thumb:
                free = wall_place_opposed.free_thumb(self, image, place_palm, place_wrist, shown)
            placed = wall_model_place.place(self, image, place_palm, shown, place_wrist, free,
                                            cfg.wall_model_place_opposed_wrist)
            if cfg.wall_model_place_opposed_side and free:  # (wall_report_thumb.thumb_side)
                placed = wall_report_thumb.thumb_side(placed, shown, free, place_wrist)
            res.points.update(placed)  # lost fingers where the hand model puts them (wall_model_place)
        else:
            placed = {}
        if not (thumb_thin or thumb_far):  # (on a thin-bump frame the withheld points stay withheld: _thin, _far_r)
            if dropped_coinc and cfg.wall_report_coincide_keep:  # the model placed nothing: kept
                wall_report_order.keep_unplaced(res.points, dropped_coinc, placed, pos)  # (wall_report_coincide_keep)
            if dropped_order and cfg.wall_report_off_order_keep:  # the model placed nothing: kept
                wall_report_order.keep_unplaced(res.points, dropped_order, placed, pos)  # (wall_report_off_order_keep)
            if dropped_thumb:  # the model placed nothing: kept
                wall_report_wrist.keep_unplaced(res.points, dropped_thumb, placed)  # (wall_report_on_thumb_r)
            if dropped_meas and cfg.wall_report_meas_off_hand_keep:  # the model placed nothing: kept
                wall_report_wrist.keep_unplaced(res.points, dropped_meas, placed)  # (wall_report_meas_off_hand_keep)
            if dropped_wrist and cfg.wall_report_wrist_side_keep:  # the model placed nothing: kept
                wall_report_wrist.keep_unplaced(res.points, dropped_wrist, placed)  # (wall_report_wrist_side_keep)
        if cfg.wall_ring_bump > 0 and self._sat_wall and cfg.method == "refined" and not (thumb_thin or thumb_far):
            named = wall_ring_bump.apply(self, image, res.points, palm_now, pos["wrist"], measured)
            if named:  # the ring at its own bump beside the stacked index and middle (wall_ring_bump)
                placed = {**placed, **{k: res.points[k] for k in named if res.points[k] is not None}}
        thumb_hold = False
        if cfg.wall_thumb_peak_hide > 0 and self._sat_wall and cfg.method == "refined":
            if thumb_thin:  # the thumb hidden behind the index: held, middle and ring named (_hide)
                if self._thin_last != self.frame - 1:
                    self._thin_first = self.frame
                self._thin_last = self.frame
                thumb_hold = wall_thumb_hide.apply(self, image, res.points, palm_now, pos["wrist"], self._thin_first)
            wall_thumb_hide.note_thumb(self, self.frame, res.points.get("thumb"))
        res.extra = {"little": (float(pos["little"][0]), float(pos["little"][1])),
                     "palm": (float(pos["wrist"][0] - self._wrist_offset[0]),
                              float(pos["wrist"][1] - self._wrist_offset[1]))}
        if thumb_hold:
            res.extra["thumb_hidden_hold"] = True
        if placed:
            res.extra["placed"] = sorted(placed)
        if peak_thumb is not None:
            res.extra["thumb_peak"] = True
        if thumb_low:
            res.extra["thumb_low"] = True
        if thumb_thin:
            res.extra["thumb_thin"] = True
        if thumb_far:
            res.extra["thumb_far"] = True
        if dropped_order:
            res.extra["off_order"] = dropped_order
        return res

    def _black_hat(self, crop: np.ndarray) -> np.ndarray:
        """The dark rims of a feature crop (as :meth:`Extractor.rim_tips` finds them): black-hat
        of 0.6 tip radii of the lightly blurred window, float32, grey levels."""
        r = self.hand.radius
        img = crop.astype(np.float32)
        if self.hand.polarity < 0:
            img = 255.0 - img
        img = cv2.GaussianBlur(img, (0, 0), max(0.8, 0.1 * r))
        ks = max(3, int(round(0.6 * r)) | 1)
        return cv2.morphologyEx(img, cv2.MORPH_BLACKHAT, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (ks, ks)))

    def _rim_side(self, bh: np.ndarray, win: Window, c: Candidate) -> float:
        """The thumb's body behind a rim candidate (``thumb_rim_side_frac``): the stronger of its
        two side outlines, the mean black-hat (grey levels) on lines 0.8-1.2 tip radii either side
        of its axis, from 0.3 to 2 radii behind the cap (the half-ring's direction). A rim of the
        palm (a crease, the shading by the thumb's lower edge) has no such outline behind it."""
        r = self.hand.radius
        d = np.asarray(c.direction, float)
        n = np.array([-d[1], d[0]])
        ts = np.arange(0.3 * r, 2.0 * r, 0.5)
        base = c.uv - np.array(win[:2], float)
        best = 0.0
        for side in (-1.0, 1.0):
            for o in (0.8, 1.0, 1.2):
                pts = base[None, :] - ts[:, None] * d[None, :] + side * o * r * n[None, :]
                v = cv2.remap(bh, pts[:, 0].astype(np.float32).reshape(1, -1), pts[:, 1].astype(np.float32).reshape(1, -1),
                              cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)[0]
                best = max(best, float(v.mean()))
        return best

    def _passers_by(self, proposals: dict[str, Candidate], preds, speeds) -> None:
        """A fast tip passing close by a still one (``refined``, ``pass_check``): a finger folding
        past its neighbour's tip, in front of it in an oblique view. Near each other their
        candidates are ambiguous, and the still tip's filter followed the passing one (M seed 0,
        right view: the ring tip slid onto the folding middle tip and went down with it). Within
        ``pass_dist_r`` tip radii of a tip moving at least ``pass_speed_r`` radii per frame
        (relative to the palm), a
        tip moving at most half as fast keeps no candidate farther than ``pass_keep_r`` from
        its prediction (it coasts: it stays), and the fast one takes no candidate within
        ``pass_keep_r`` of the still one's prediction. In place."""
        cfg, r = self.cfg, self.hand.radius
        live = [k for k in TRACKED if not self.finger_lost[k] and not self.folded.get(k)]
        for a in live:
            if speeds[a] < cfg.pass_speed_r * r:
                continue
            for b in live:
                if b == a or speeds[b] > 0.5 * speeds[a]:
                    continue
                if fastdist.dist(preds[a], preds[b]) > cfg.pass_dist_r * r:
                    continue
                cb = proposals.get(b)
                if cb is not None and math.hypot(*(cb.uv - preds[b])) > cfg.pass_keep_r * r:
                    proposals.pop(b)
                ca = proposals.get(a)
                if ca is not None and math.hypot(*(ca.uv - preds[b])) < cfg.pass_keep_r * r:
                    proposals.pop(a)

    def _fold_search(self, image, name: str, pred: np.ndarray, palm: np.ndarray,
                     lost: bool = False, settle: bool = False) -> Candidate | None:
        """:meth:`_fold_candidate`, run on every ``fold_idle_every``-th frame only once it has found
        nothing on ``fold_idle_after`` of its frames in a row (speed; see TrackerConfig: by default
        a folded tip's settle search only, ``fold_idle_settle_only``). A skipped frame returns None,
        as a search that finds nothing does (its ``_fold_seen`` is None then already). The count
        restarts at each (re)start (``_start``), when the finger's state (folded, lost) changes, and
        while the finger is above the fold zone (no search is made there)."""
        cfg = self.cfg
        every, after = cfg.fold_idle_every, cfg.fold_idle_after
        folding_too = cfg.fold_idle_folding and not lost and self._more_dark  # (fold_idle_folding)
        if every <= 1 or (cfg.fold_idle_settle_only and not settle and not folding_too):
            return self._fold_candidate(image, name, pred, palm, lost, settle)
        st = self._fold_idle
        key = (bool(self.folded.get(name)), bool(lost), bool(settle))
        k0, k = st.get(name, (key, 0))
        if k0 != key:
            k = 0
        if k >= after and (k - after) % every != every - 1:
            st[name] = (key, k + 1)
            return None
        c = self._fold_candidate(image, name, pred, palm, lost, settle)
        searching = lost or settle or float((pred - palm) @ _rot(self.hand.directions[name], self._turn_est)) <= (
            cfg.fold_zone * self._reach[name] * self.hand.palm_radius)
        st[name] = (key, k + 1 if searching and self._fold_seen.get(name) is None else 0)
        return c

    def _coast_rescan(self, image, name: str, pred: np.ndarray, cands: list[Candidate]) -> None:
        """``coast_rescan_r`` (``refined``, dark background): ``name`` had no candidate last frame (not folded, not
        lost): its tip is looked for again in a window of ``coast_rescan_r`` tip radii
        (half-size) around its prediction ``pred`` (px), at the extraction's full resolution and
        with no other fingertip's peak setting the relative threshold (config.py). New candidates
        (farther than half a radius from those of the finger's own window) are appended to
        ``cands`` in place; the association gates them as any other."""
        if self.finger_lost.get(name) or self.folded.get(name) or self.missed.get(name, 0) < 1:
            return
        r = self.hand.radius
        half = self.cfg.coast_rescan_r * r
        h, w = self._shape
        win = (int(max(0, math.floor(pred[0] - half))), int(max(0, math.floor(pred[1] - half))),
               int(min(w, math.ceil(pred[0] + half) + 1)), int(min(h, math.ceil(pred[1] + half) + 1)))
        if win[2] - win[0] < 4 or win[3] - win[1] < 4:
            return
        for c in self.extractor.extract_crop(feature_crop(image, self.bg, win), (win[0], win[1])):
            if not any(math.hypot(*(c.uv - q.uv)) <= 0.5 * r for q in cands):
                cands.append(c)

    def _merge_axis_drop(self, a: str, b: str, drop: str, pos: dict, palm: np.ndarray) -> str:
        """``merge_axis_r`` (``refined``): of two merged fingers of index..ring, the one lying
        more than ``merge_axis_r`` tip radii farther across from its own axis line than the other
        from its own is dropped; otherwise ``drop`` (the coasting rule's choice) stands. ``pos``:
        each filter's point px; ``palm``: the palm centre px. The axis line of a finger: through
        the open hand's tip place relative to the palm centre, along its direction, both turned
        with the hand (as :meth:`_axis_check`); a folding or folded tip stays near it."""
        if a not in FOLDING or b not in FOLDING:
            return drop
        hand, turn = self.hand, self._turn_est

        def lat(k):
            d = _rot(hand.directions[k], turn)
            q = pos[k] - (palm + _rot(hand.tips[k] - hand.palm_centre, turn))
            return abs(float(q[0] * d[1] - q[1] * d[0]))

        la, lb = lat(a), lat(b)
        m = self.cfg.merge_axis_r * hand.radius
        if la > lb + m:
            return a
        if lb > la + m:
            return b
        return drop

    def _note_fall(self, vel: dict[str, np.ndarray]) -> None:
        """Each of index..little measured last frame: its speed down its axis relative to the
        palm (px/frame, the filter's velocity; ``fold_coast_band``), kept while it coasts."""
        fall = self._fall
        for k in FOLDING:
            if self.missed.get(k, 1) == 0 and not self.folded.get(k):
                ax = _rot(self.hand.directions[k], self._turn_est)
                fall[k] = -float((vel[k] - vel["wrist"]) @ ax)

    def _coasting(self, name: str) -> bool:
        """Is ``name`` (tracked, not folded) coasting long enough (``fold_coast_band`` frames
        without a candidate), and was it coming down its axis fast when it last had one (at least
        ``pass_speed_r`` tip radii per frame relative to the palm: folding, not a still tip held
        by the passer-by rule), that its fold search runs as a lost finger's, along its whole
        axis line over the palm (``refined``, dark background)?"""
        n = self.cfg.fold_coast_band
        if not n or not self._more_dark or self.missed.get(name, 0) < n:
            return False
        return self._fall.get(name, 0.0) >= self.cfg.pass_speed_r * self.hand.radius

    def _axis_check(self, proposals: dict[str, Candidate], palm: np.ndarray) -> None:
        """Drop a proposal of index..little lying on a neighbour's axis line (``refined``,
        ``axis_check_r``): more than ``axis_check_r`` tip radii across from its own finger's line
        (through the open hand's tip place relative to the palm centre, along its direction, both
        turned with the hand) and within ``axis_near_r`` of a neighbouring finger's line. A
        folding finger's filter otherwise slid up the neighbour's body onto its tip (the oblique
        right view of M, IM, TM seed 0). Only a finger last seen coming down its axis fast (see
        :meth:`_coasting`) is judged, lost ones included (re-acquired at the open-hand place, the
        folding middle took the ring's tip there, IM seed 0); folded ones are not; nor any while
        the hand's turn estimate exceeds ``axis_check_max_turn`` deg. In place."""
        hand, r = self.hand, self.hand.radius
        order = FOLDING
        lines = {}
        turn = self._turn_est
        if abs(turn) > self.cfg.axis_check_max_turn:
            return  # the turn estimate from the few tips left extended: the lines are no guide
        for k in order:
            d = _rot(hand.directions[k], turn)
            lines[k] = (palm + _rot(hand.tips[k] - hand.palm_centre, turn), d)

        def lat(k, uv):
            p, d = lines[k]
            q = uv - p
            return abs(float(q[0] * d[1] - q[1] * d[0]))

        for i, k in enumerate(order):
            c = proposals.get(k)
            if c is None or self.folded.get(k):
                continue
            if self._fall.get(k, 0.0) < self.cfg.pass_speed_r * r:
                continue  # not coming down its axis (folding): a still or rising tip is not judged
            own = lat(k, c.uv)
            if own <= self.cfg.axis_check_r * r:
                continue
            near = self.cfg.axis_near_r * r
            if any(lat(order[j], c.uv) < near for j in (i - 1, i + 1) if 0 <= j < len(order)):
                proposals.pop(k)

    def _fold_candidate(self, image, name: str, pred: np.ndarray, palm: np.ndarray,
                        lost: bool = False, settle: bool = False) -> Candidate | None:
        """A finger folding over the palm (``refined``): its tip, curled down, is the rounded lower
        end of the folded finger, pointing toward the wrist (the paper's direction vector flipped
        from "up" to "down"), on the finger's axis below the PIP knuckle that now tops the
        silhouette, about ``fold_expect_r`` tip radii below it (the middle and distal phalanges'
        length in tip radii). Looked for once the tracked point has come down the axis below
        ``fold_zone`` of the open hand's reach. A ``lost`` finger has no knuckle point: its tip is
        looked for on its axis line ``fold_palm_r`` radii above the palm centre. The tip is found
        as a dark rounded end inside the hand mask (:meth:`_dark_tips`), the one nearest the
        expected place wins. None when the finger is not folding or no end is found."""
        cfg, hand, r = self.cfg, self.hand, self.hand.radius
        ax = _rot(hand.directions[name], self._turn_est)
        n = np.array([-ax[1], ax[0]])
        top = cfg.fold_zone * self._reach[name] * hand.palm_radius
        a = float((pred - palm) @ ax)
        rho = hand.palm_radius
        band = None
        if lost and cfg.fold_lost_band and self._more:
            # anywhere on its axis line over the palm, from fold_lost_bottom to fold_lost_top palm
            # radii above the palm centre (how far down a folded tip ends depends on the hand and
            # on how far it curls): the lowest rounded end there is the tip
            band = (cfg.fold_lost_bottom * rho, cfg.fold_lost_top * rho)
            expect = pred + (0.5 * (band[0] + band[1]) - a) * ax
            lat_max = 1.5 * cfg.fold_lateral_r * r
        elif lost:
            # the open-hand place, moved down its axis line to the expected height over the palm
            expect = pred + (cfg.fold_palm_r * r - a) * ax
            lat_max = 1.5 * cfg.fold_lateral_r * r
        elif settle and cfg.fold_seam_hold and self._seam_held.get(name):
            # (fold_seam_hold) found above the seam of its cap on the surface below: it lies on that
            # surface, and a lower end is that surface's or another's
            self._fold_seen[name] = None
            return None
        elif settle:
            # a folded tip: a lower end of the same finger within fold_settle_r below it
            band = (max(a - cfg.fold_settle_r * r, cfg.fold_lost_bottom * rho), a - 0.7 * r)
            if band[1] - band[0] < r:
                self._fold_seen[name] = None
                return None
            expect = pred + (0.5 * (band[0] + band[1]) - a) * ax
            lat_max = cfg.fold_lateral_r * r
        elif a > top:
            self._fold_seen[name] = None
            return None
        elif cfg.fold_band and self._more:
            # anywhere on the finger's body below the tracked point (the PIP knuckle it stopped
            # on, or the end of the middle phalanx it followed down): its lowest rounded end there
            lo = a - (cfg.fold_expect_r + cfg.fold_span_r) * r
            band = (max(lo, cfg.fold_lost_bottom * rho), a - 0.5 * r)
            if band[1] - band[0] < r:
                self._fold_seen[name] = None
                return None
            expect = pred + (0.5 * (band[0] + band[1]) - a) * ax
            lat_max = cfg.fold_lateral_r * r
        else:
            expect = pred - cfg.fold_expect_r * r * ax
            lat_max = cfg.fold_lateral_r * r
        h, w = self._shape
        half = 2.5 * r
        if band is None:
            centres = [expect]
            span = cfg.fold_span_r * r
        else:
            # windows of the usual size tiled along the band: in one long window the folded tip
            # was not among the few best groups of the extraction (max_candidates)
            span = 0.5 * (band[1] - band[0])
            k = max(1, int(math.ceil(2.0 * span / (cfg.fold_tile_step_r * r))))  # (fold_tile_step_r)
            centres = [expect + t * ax for t in np.linspace(-span, span, k + 1)] if k > 1 else [expect]
        best, bd = None, None
        cos_d = math.cos(math.radians(cfg.fold_direction_deg))
        taken_on = fold_taken.active(self)  # (vision/fold_taken.py)
        passing = [] if fold_rank.active(self) else None  # (vision/fold_rank.py: every end that passes)
        seen: list[np.ndarray] = []
        # one hand mask over all the windows and the finger's body above them (the body test)
        cs = np.array(centres)
        mwin = (int(max(0, cs[:, 0].min() - half - 3 * r)), int(max(0, cs[:, 1].min() - half - 3 * r)),
                int(min(w, cs[:, 0].max() + half + 3 * r + 1)), int(min(h, cs[:, 1].max() + half + 3 * r + 1)))
        mask = fastmask.hand_mask_bool(image, self.bg, mwin, hand.polarity) if mwin[2] > mwin[0] and mwin[3] > mwin[1] else None
        crops = []
        for ctr in centres:
            win = (int(max(0, ctr[0] - half)), int(max(0, ctr[1] - half)),
                   int(min(w, ctr[0] + half + 1)), int(min(h, ctr[1] + half + 1)))
            if win[2] - win[0] < 4 or win[3] - win[1] < 4:
                continue
            crops.append((win, feature_crop(image, self.bg, win)))
        # dark ends first; bright ones (fold_bright) only where no dark end passed: taken
        # alongside, a bright end flip-flopped with the dark cap and the fold was never confirmed
        # (TIR seed 0), so when a dark one passes the bright search is spared (speed)
        stay = False  # (fold_settle_stay) the folded tip's own dark end found where it is
        for bright in ((False, True) if cfg.fold_bright and self._more else (False,)):
            if best is not None or (bright and stay):
                break
            for win, crop in crops:
                for c in self._dark_tips(image, crop, win, -ax, bright=bright):
                    if not c.edge_found:
                        continue
                    self.extractor.refine(c)
                    if (settle and not bright and cfg.fold_settle_stay and not stay
                            and math.hypot(*(c.uv - pred)) < 0.7 * r and float(c.direction @ -ax) >= cos_d):
                        stay = True
                    if any(fastdist.dist(c.uv, q) < 0.5 * r for q in seen):
                        continue  # (windows overlap)
                    seen.append(c.uv)
                    off = c.uv - expect
                    along, lat = -float(off @ ax), abs(float(off @ n))
                    if abs(along) > span or lat > lat_max or float(c.direction @ -ax) < cos_d:
                        continue
                    if mask is None or not self._body_above(mask, mwin, c.uv, ax, n, r, 2.0 * r):
                        continue  # nothing of the finger above it: a gap between fingers, not a folded tip
                    if float((c.uv - palm) @ ax) < 0.0:
                        continue  # below the palm centre: not a folded tip
                    if taken_on and fold_taken.refused(self, name, c.uv, r, palm):
                        continue  # (fold_taken_r) another folded finger's point: that finger's end
                    # (in a band the lowest end is the tip: the finger's other segment ends lie above it)
                    dist = math.hypot(along, lat) if band is None else -along + 0.5 * lat
                    if bd is not None and dist >= bd and passing is None:
                        continue  # (speed: no better than the best so far, so not worth the set-up frame's search)
                    if bright and cfg.fold_bright_seam > 0 and self._seam_above(image, c.uv, ax, r):
                        continue  # another surface's end in front: a seam cuts its tip disc
                    if (self._was_there(c.uv, palm, -ax, getattr(c, "bright", False))
                            and not self._static_new(image, name, c, palm)):
                        continue  # the palm as the open hand showed it (a crease, a shading line)
                    if passing is not None:
                        passing.append((c, dist))
                        if bd is not None and dist >= bd:
                            continue
                    best, bd = c, dist
        if passing is not None:  # (fold_rank_r) gathered for the view's joint assignment, or its choice
            if getattr(self, "_rank_gathering", False):
                self._rank_list = passing
                return None
            best = fold_rank.choose(self, name, passing, best)
        # seen on fold_confirm frames in a row at rest relative to the tracked point (the knuckle
        # it stopped on): the fold is over (while the tip still curls, the end found is a part of
        # the turning finger, and a fixed feature of the palm does not keep up with a moving
        # point); a lost finger has no point: at rest in the image. (The palm centre itself
        # wanders as fingers fold over the palm.)
        prev = self._fold_seen[name]
        robust = cfg.fold_still_n > 0 and not lost and not settle  # (vision/fold_still.py)
        if best is None:
            self._fold_seen[name] = None
            if robust:
                fold_still.note(self, name, None)
            return None
        if cfg.fold_seam_place > 0 and getattr(best, "bright", False) and self._more_dark:
            self._seam_place(image, best, ax, r)
        rel = best.uv - (0.0 if lost else pred)
        if prev is not None and math.hypot(*(rel - prev[0])) < cfg.fold_still_r * r:
            self._fold_seen[name] = (rel, prev[1] + 1)
        else:
            self._fold_seen[name] = (rel, 1)
        if robust:
            fold_still.note(self, name, rel)
        if self._fold_seen[name][1] < cfg.fold_confirm:
            if robust and self._fold_seen[name][1] == 1 and fold_still.confirm(self, name, rel, r):
                self._fold_seen[name] = (rel, cfg.fold_confirm)  # (as after the old test's confirmation)
            else:
                if cfg.fold_agree_r > 0:  # (vision/fold_agree.py: the other view's fold may confirm it)
                    self._fold_pending[name] = (self.frame, best)
                return None
        if robust:
            fold_still.clear(self, name)
        if cfg.fold_seam_hold:
            self._seam_held[name] = bool(getattr(best, "seam_placed", False))
        return best

    def _seam_above(self, image, uv: np.ndarray, ax: np.ndarray, r: float) -> bool:
        """``fold_bright_seam``: does a dark seam cut the tip disc of a bright end at ``uv``, between
        its centre and one tip radius up the finger's axis ``ax``? Sampled on the feature image on
        the axis and 0.3 radii either side of it: the median of the three lines' darkest steps
        below ``fold_bright_seam`` times the centre's level is the end of another surface (the
        thumb's body or the palm's edge below a folded tip, whose own shaded end is the seam),
        not a folded tip (its disc is one surface)."""
        got = self._crop_levels(image, uv, int(math.ceil(1.6 * r)) + 2)
        if got is None:
            return False
        level, c0 = got
        n = np.array([-ax[1], ax[0]])
        ts = np.arange(0.25 * r, 1.0 * r + 1e-6, 1.0)
        pts = (uv[None, None, :] + ts[:, None, None] * ax[None, None, :]
               + (np.array([-0.3, 0.0, 0.3]) * r)[None, :, None] * n[None, None, :])
        # the darkest step of each of the three lines, their median (a curved outline crosses
        # each line at its own step)
        return bool(np.median(level(pts).min(axis=0)) < self.cfg.fold_bright_seam * c0)

    def _crop_levels(self, image, uv, half: int):
        """The feature image's levels in a crop of ``half`` px around ``uv``: (``level``, ``c0``),
        ``level(p)`` the nearest pixel's level at the points ``p`` (..., 2) (clipped into the crop),
        ``c0`` the mean level of ``uv`` and its 4 neighbours; None when the crop is under 4 px."""
        h, w = self._shape
        x0, y0 = int(max(0, uv[0] - half)), int(max(0, uv[1] - half))
        x1, y1 = int(min(w, uv[0] + half + 1)), int(min(h, uv[1] + half + 1))
        if x1 - x0 < 4 or y1 - y0 < 4:
            return None
        f = feature_crop(image, self.bg, (x0, y0, x1, y1)).astype(np.float32)

        def level(p):
            j = np.clip(np.round(p[..., 0] - x0).astype(int), 0, x1 - x0 - 1)
            i = np.clip(np.round(p[..., 1] - y0).astype(int), 0, y1 - y0 - 1)
            return f[i, j]

        c0 = level(uv[None, :] + np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])).mean()
        return level, c0

    def _seam_place(self, image, c: Candidate, ax: np.ndarray, r: float) -> bool:
        """``fold_seam_place``: a bright end that won a fold search with a dark seam above it, between
        0.25 and ``fold_seam_reach_r`` tip radii up the finger's axis ``ax`` (its level below
        ``fold_seam_frac`` of the end's own), is the surface below the folded tip (the thumb lying
        across the palm, the palm's lower edge): the seam is the folded cap's own shaded underside,
        and the cap's sphere ends where the seam meets that surface. The tip is put
        ``fold_seam_place`` tip radii up the axis from that step (the seam's lower edge: the
        median over three lines, on the axis and 0.3 radii either side, of the first sample
        below the threshold), at the same place across the axis. Measured on the renders (TI
        seeds 0-2, both views, the final frame): the true tip 0.75-1.0 tip radii above the step,
        the chosen end 10-16 px below the true tip. In place; True when moved."""
        cfg = self.cfg
        reach = cfg.fold_seam_reach_r * r
        uv = c.uv
        got = self._crop_levels(image, uv, int(math.ceil(reach + 0.5 * r)) + 2)
        if got is None:
            return False
        level, c0 = got
        n = np.array([-ax[1], ax[0]])
        ts = np.arange(0.25 * r, reach + 1e-6, 0.5)
        offs = np.array([-0.3, 0.0, 0.3]) * r
        pts = uv[None, None, :] + ts[:, None, None] * ax[None, None, :] + offs[None, :, None] * n[None, None, :]
        L = level(pts)  # (len(ts), 3)
        hit = L.min(axis=0) < cfg.fold_seam_frac * c0
        if hit.sum() < 2:
            return False  # no seam across the end: its own disc, the folded tip itself
        # each line's step into the seam: going up the axis, where its level first falls half way
        # from the end's own (its first samples) to the seam's darkest (a wide shaded band has a
        # flat floor and its steepest fall at its upper end, the cap's lit part: not the step)
        steps = []
        for j in np.nonzero(hit)[0]:
            line = L[:, j]
            k_min = int(line.argmin())
            top = float(line[:3].max())
            half_way = 0.5 * (top + float(line[k_min]))
            below = np.nonzero(line[:k_min + 1] < half_way)[0]
            if len(below) == 0 or below[0] == 0:
                continue
            k = int(below[0])
            a, b = float(line[k - 1]), float(line[k])  # a >= half_way > b: interpolated
            steps.append(float(ts[k - 1] + (ts[k] - ts[k - 1]) * (a - half_way) / max(a - b, 1e-6)))
        if len(steps) < 2:
            return False
        t_step = float(min(steps))  # the line nearest the cap's lowest point meets the seam first
        c.uv = uv + (t_step + cfg.fold_seam_place * r) * ax
        c.direction = -ax.copy()
        c.seam_placed = True
        if cfg.fold_seam_centre:
            self._seam_centre(image, c, ax, r)
        return True

    def _seam_centre(self, image, c: Candidate, ax: np.ndarray, r: float) -> None:
        """``fold_seam_centre``: a tip placed by :meth:`_seam_place` keeps the lower surface's end's
        place across the axis, which is not the cap's: centre it between the folded cap's two side
        edges, measured across the axis ``fold_seam_centre_up`` tip radii above it (the cap's
        widest part), when both are found and 1.2-3 tip radii apart. In place."""
        from handmimic.vision.extract import _side_edges
        h, w = self._shape
        n = np.array([-ax[1], ax[0]])
        p = c.uv + self.cfg.fold_seam_centre_up * r * ax
        half = int(math.ceil(3.0 * r)) + 2
        x0, y0 = int(max(0, p[0] - half)), int(max(0, p[1] - half))
        x1, y1 = int(min(w, p[0] + half + 1)), int(min(h, p[1] + half + 1))
        if x1 - x0 < 4 or y1 - y0 < 4:
            return
        f = feature_crop(image, self.bg, (x0, y0, x1, y1)).astype(np.float32)
        sides = _side_edges(f, p - np.array([x0, y0], float), n, r, min_contrast=self.extractor.min_contrast)
        if sides is None or not 1.2 * r <= sides[1] - sides[0] <= 3.0 * r:
            return
        c.uv = c.uv + 0.5 * (sides[0] + sides[1]) * n

    def _cap_centre(self, image, c: Candidate, ax: np.ndarray, r: float) -> bool:
        """``fold_cap_centre``: a dark folded end at ``c.uv`` put at its shaded cap's centre along
        the finger's axis ``ax`` (unit, image coords, toward the knuckle). The feature image is
        sampled on the axis and 0.3 tip radii either side (median of the three), from 2.5 radii
        below to 1.5 above; the cap's level is that 0.5 radii below the point (inside the cap
        whether the point is at its centre or on its upper edge). Each end of the cap is where the
        level first rises half way from it to the brightest level beyond on that side (the lit
        phalanx above, the palm below), each side's rise at least the extractor's edge contrast;
        the point moves to their mid-point when the cap is 1.2-3 tip radii long and the move is
        under 1.2 radii. The sphere of a folded distal cap projects to a disc whose centre is the
        tip (synth/scene.py), so a point already at the centre stays. In place; True when moved."""
        got = self._crop_levels(image, c.uv, int(math.ceil(2.8 * r)) + 2)
        if got is None:
            return False
        level, _ = got
        n = np.array([-ax[1], ax[0]])
        ts = np.arange(-2.5 * r, 1.5 * r + 1e-6, 0.5)
        offs = np.array([-0.3, 0.0, 0.3]) * r
        pts = c.uv[None, None, :] + ts[:, None, None] * ax[None, None, :] + offs[None, :, None] * n[None, None, :]
        L = np.median(level(pts), axis=1)  # (len(ts),)
        k0 = int(np.argmin(np.abs(ts + 0.5 * r)))
        ref = float(L[k0])
        mc = self.extractor.min_contrast
        ends = []
        for rng in (range(k0, len(ts)), range(k0, -1, -1)):  # up, then down
            idx = list(rng)
            top = float(L[idx].max())
            if top - ref < mc:
                return False
            half = 0.5 * (ref + top)
            hit = None
            for a, b in zip(idx[:-1], idx[1:]):
                if L[a] < half <= L[b]:
                    hit = float(ts[a] + (ts[b] - ts[a]) * (half - L[a]) / max(float(L[b] - L[a]), 1e-6))
                    break
            if hit is None:
                return False
            ends.append(hit)
        length = ends[0] - ends[1]
        mid = 0.5 * (ends[0] + ends[1])
        if not 1.2 * r <= length <= 3.0 * r or abs(mid) >= 1.2 * r:
            return False
        c.uv = c.uv + mid * ax
        return True

    def _unfold_candidate(self, image, name: str, palm: np.ndarray) -> Candidate | None:
        """A folded finger stretched out again: a clear tip pointing the open hand's way, near
        where the open hand had it (turned with the hand), beyond the fold zone, and not another
        tracked finger's."""
        cfg, hand, r = self.cfg, self.hand, self.hand.radius
        place = palm + _rot(hand.tips[name] - hand.palm_centre, self._turn_est)
        d_open = _rot(hand.directions[name], self._turn_est)
        half = cfg.window_max_r * r  # as wide as a lost finger's search: the palm centre wanders
        h, w = self._shape
        win = (int(max(0, place[0] - half)), int(max(0, place[1] - half)),
               int(min(w, place[0] + half + 1)), int(min(h, place[1] + half + 1)))
        best, key = None, None
        if win[2] - win[0] >= 4 and win[3] - win[1] >= 4:
            top = cfg.fold_zone * self._reach[name] * hand.palm_radius
            others = [self.filters[k].position for k in FIVE if k != name and not self.finger_lost[k]]
            for c in self.extractor.extract_crop(feature_crop(image, self.bg, win), win[:2]):
                if not c.edge_found or c.strength < 0.3 or float(c.direction @ d_open) < math.cos(math.radians(40)):
                    continue
                self.extractor.refine(c)
                if float((c.uv - palm) @ d_open) < top:
                    continue
                if abs(float((c.uv - place) @ np.array([-d_open[1], d_open[0]]))) > 2.0 * r:
                    continue  # off the finger's line: a neighbour's tip
                if any(math.hypot(*(c.uv - q)) < 2.0 * r for q in others):
                    continue  # a neighbour's tip
                k = (c.count, c.score)
                if key is None or k > key:
                    best, key = c, k
        n = self._unfold_seen.get(name, 0) + 1 if best is not None else 0
        self._unfold_seen[name] = n
        return best if n >= 1 else None

    def _was_there(self, uv: np.ndarray, palm: np.ndarray, down: np.ndarray, bright: bool = False) -> bool:
        """Was a dark (``bright``: a bright) rounded end there in the open hand already (the same
        search in the set-up frame, at the same place relative to the palm centre, within ``fold_static_r`` tip
        radii along the finger's axis and ``fold_static_lateral_r`` across it)? Then it is a
        crease or a shading line of the palm, not a folded tip. (A plain
        image difference would not do: a folded tip may lie where the finger's own base was.)"""
        cfg = self.cfg
        ref = getattr(self, "_setup_image", None)
        if ref is None or cfg.fold_static_r <= 0 or not self._more or ref.shape[:2] != self._shape:
            return False
        r = self.hand.radius
        h, w = self._shape
        q = uv - (palm - self._setup_palm)
        half = 2.5 * r
        win = (int(max(0, q[0] - half)), int(max(0, q[1] - half)),
               int(min(w, q[0] + half + 1)), int(min(h, q[1] + half + 1)))
        if win[2] - win[0] < 4 or win[3] - win[1] < 4:
            return False
        crop = feature_crop(ref, self.bg, win)
        # along the finger's axis within fold_static_r, across it within fold_static_lateral_r: a
        # crease or shading line runs across the finger, and where on it the search puts the
        # line's "end" shifts along it with the window and the reorientation (IM seed 1 right
        # view at 1280x720: the lower palm's shading line found 1.1 r across from the set-up's)
        n = np.array([-down[1], down[0]])
        lat = max(cfg.fold_static_r, cfg.fold_static_lateral_r)
        return any(c.edge_found and abs(float((c.uv - q) @ down)) < cfg.fold_static_r * r
                   and abs(float((c.uv - q) @ n)) < lat * r
                   for c in self._dark_tips(ref, crop, win, down, bright=bright))

    def _static_new(self, image, name: str, c: Candidate, palm: np.ndarray) -> bool:
        """``fold_static_change`` (refined): is the end ``c`` of finger ``name`` that `_was_there`
        found in the set-up frame new all the same: its disc now darker (a ``bright`` end:
        brighter) than that place was by more than ``fold_static_change`` x the hand's tip
        contrast, while no other long finger is folded or below its fold zone?"""
        frac = self.cfg.fold_static_change
        if frac <= 0 or not self._more_dark or self.hand.contrast <= 0:
            return False
        for k in ("index", "middle", "ring", "little"):
            # another long finger folded or folding over the palm darkens its creases too (its
            # shadow, its body passing): the change is no evidence then (IMR seed 14, left view:
            # a crease below the ring, darkened by the folding middle, taken mid-fold, 15 px off)
            if k == name or self.finger_lost.get(k):
                continue
            ax = _rot(self.hand.directions[k], self._turn_est)
            top = self.cfg.fold_zone * self._reach[k] * self.hand.palm_radius
            if self.folded.get(k) or float((self.filters[k].position - palm) @ ax) <= top:
                return False
        d = self._static_change(image, c.uv, palm)
        return (-d if getattr(c, "bright", False) else d) > frac * self.hand.contrast

    def _static_change(self, image, uv: np.ndarray, palm: np.ndarray) -> float:
        """How much darker (grey levels, > 0 darker; ``bright``-blind: the absolute value is the
        caller's) the disc of 0.8 tip radii around ``uv`` is now than the same place relative to
        the palm centre was in the set-up frame: the mean of each disc, so a shift of a few px
        of the wandering palm centre moves it little. 0.0 when there is no set-up frame."""
        ref = getattr(self, "_setup_image", None)
        if ref is None or ref.shape[:2] != self._shape:
            return 0.0
        r = self.hand.radius
        rr = max(1.0, 0.8 * r)

        def disc(img, p):
            h, w = self._shape
            x0, y0 = int(max(0, math.floor(p[0] - rr))), int(max(0, math.floor(p[1] - rr)))
            x1, y1 = int(min(w, math.ceil(p[0] + rr) + 1)), int(min(h, math.ceil(p[1] + rr) + 1))
            if x1 - x0 < 2 or y1 - y0 < 2:
                return None
            g = img[y0:y1, x0:x1]
            g = g.mean(axis=2) if g.ndim == 3 else g
            yy, xx = np.mgrid[y0:y1, x0:x1]
            m = (xx - p[0]) ** 2 + (yy - p[1]) ** 2 <= rr * rr
            return float(g[m].mean()) if m.any() else None

        a, b = disc(image, uv), disc(ref, uv - (palm - self._setup_palm))
        return 0.0 if a is None or b is None else (b - a) * float(self.hand.polarity or 1)

    @staticmethod
    def _body_above(mask: np.ndarray, win: Window, uv: np.ndarray, ax: np.ndarray, n: np.ndarray,
                    r: float, length: float) -> bool:
        """Does the hand mask (of window ``win``) cover the finger's body above a folded tip at
        ``uv``: from one radius to ``length`` px up the axis ``ax``, within 0.4 radii of it?"""
        ts = np.arange(1.0 * r, max(length, 1.0 * r) + 1e-6, 0.5 * r)
        pts = np.concatenate([uv[None, :] + ts[:, None] * ax[None, :] + o * r * n[None, :]
                              for o in (-0.4, 0.0, 0.4)])
        j = np.round(pts[:, 0] - win[0]).astype(int)
        i = np.round(pts[:, 1] - win[1]).astype(int)
        inside = (i >= 0) & (i < mask.shape[0]) & (j >= 0) & (j < mask.shape[1])
        if np.count_nonzero(inside) / inside.size < 0.5:  # (inside.mean(): the same float)
            return False
        return float(mask[i[inside], j[inside]].mean()) >= 0.9

    def _dark_tips(self, image, crop: np.ndarray, win: Window, down: np.ndarray,
                   bright: bool = False) -> list[Candidate]:
        """Candidates of tips darker than the hand around them (a fingertip folded over the palm,
        shaded against it): inside the hand mask only, the background filled with the hand's
        bright level first, so that a tip whose end also borders the background still reads as a
        dark rounded end on a bright surround. The shaded cap's semicircle responses are weak and
        mixed, so each candidate is put on the line through its centroid along ``down`` (the
        finger's direction flipped: its tip points toward the wrist), as §3.2 places a tip along
        its direction vector.

        ``bright`` (``fold_bright``): tips brighter than the hand around them instead, the plain
        extraction's polarity (a folded finger lit from the cameras' side: its rounded end in
        front of the shaded thumb or palm, CH seed 2), kept only inside the hand mask."""
        m = fastmask.hand_mask_bool(image, self.bg, win, self.hand.polarity)
        if m.shape != crop.shape or np.count_nonzero(m) / m.size < 0.2:  # (m.mean(): the same float)
            return []
        filled = crop if bright else fill_outside(crop, m, 90 if self.hand.polarity > 0 else 10)
        out = []
        ex = self.extractor
        keep = ex.min_contrast
        if self.cfg.fold_min_contrast_frac > 0 and self._more:
            # a shaded tip on the lit palm differs from it by far less than the hand from the
            # background (the set-up contrast the plain extraction's edge test is scaled to)
            ex.min_contrast = max(6.0, self.cfg.fold_min_contrast_frac * self.hand.contrast)
        try:
            for c in ex.extract_crop(filled, win[:2], invert=not bright):
                if bright:
                    j, i = int(round(c.uv[0] - win[0])), int(round(c.uv[1] - win[1]))
                    if not (0 <= i < m.shape[0] and 0 <= j < m.shape[1] and m[i, j]):
                        continue
                    c.bright = True
                cos_d = float(c.direction @ down)
                if cos_d > -0.3:  # not a clear end pointing up (a knuckle)
                    if c.strength < 0.5 or cos_d < math.cos(math.radians(self.cfg.fold_direction_deg)):
                        ex.reorient(c, down)  # mixed responses: the finger's own axis
                    if c.edge_found:
                        ex.refine(c)  # here, while the edge test is the on-hand one
                        if not bright and self.cfg.fold_cap_centre:
                            self._cap_centre(image, c, -down, self.hand.radius)
                    out.append(c)
        finally:
            ex.min_contrast = keep
        return out

    def _hand_turn(self, preds, palm: np.ndarray) -> float | None:
        """The hand's in-plane turn since the set-up (deg, image sense), from the extended tips
        that were measured last frame; None with fewer than two of them."""
        hand = self.hand
        rho = hand.palm_radius
        turns = []
        for k in TRACKED:
            if self.finger_lost[k] or self.missed[k] > 0:
                continue
            now, then = preds[k] - palm, hand.tips[k] - hand.palm_centre
            if np.linalg.norm(now) < 1.2 * rho:
                continue  # folded: its angle says little about the hand's
            turns.append(math.degrees(math.atan2(then[0] * now[1] - then[1] * now[0], float(then @ now))))
        return _median(turns) if len(turns) >= 2 else None

    def _turn(self, name: str, measured: np.ndarray | None) -> None:
        """Alpha-beta filter of a tip's direction and its rate of turn (a folding finger's tip
        turns from up, through the camera, to down in a few frames: the turn predicts where it
        points next, which tells it from the knuckle that then rises behind it)."""
        cfg = self.cfg
        pred = _rot(self.dirs[name], self.spin[name])
        if measured is None:
            self.dirs[name], self.spin[name] = pred, 0.5 * self.spin[name]
            return
        err = math.degrees(math.atan2(pred[0] * measured[1] - pred[1] * measured[0], float(pred @ measured)))
        self.dirs[name] = _rot(pred, cfg.direction_gain * err)
        self.spin[name] = float(np.clip(self.spin[name] + cfg.spin_gain * err, -40.0, 40.0))

    def _on_hand(self, image, p: np.ndarray, r: float) -> bool:
        """Is the tip point on the hand (the segmentation's foreground, a box of r/2 around it)?"""
        h, w = self._shape
        q = max(1, int(0.5 * r))
        x, y = int(round(p[0])), int(round(p[1]))
        x0, y0, x1, y1 = max(0, x - q), max(0, y - q), min(w, x + q + 1), min(h, y + q + 1)
        if x1 <= x0 or y1 <= y0:
            return False
        m = hand_mask(image, self.bg, (x0, y0, x1, y1), self.hand.polarity)
        return _mean_u8(m) > 0.3 * 255

    def _check_order(self, proposals: dict[str, Candidate], preds, palm: np.ndarray) -> None:
        """Drop proposals that would break the thumb..little angular order around the palm
        (two fingers swapping); tips near the palm centre (folded fingers) are not judged."""
        rho = self.hand.palm_radius
        pos = {k: (proposals[k].uv if k in proposals else preds[k]) for k in FIVE}

        def ang(p):
            return math.atan2(-(p[1] - palm[1]), p[0] - palm[0])

        ref = ang(self.hand.tips["middle"] - self.hand.palm_centre + palm)
        rel = {k: (ang(pos[k]) - ref + math.pi) % (2 * math.pi) - math.pi for k in FIVE}
        far = {k: fastdist.dist(pos[k], palm) > 0.9 * rho for k in FIVE}
        if self.cfg.order_skip_folds and self._more_dark:
            for k in FIVE:  # tips folded over the palm cross the others' angles
                if self.folded.get(k) or k in getattr(self, "_order_folds", ()):
                    far[k] = False
        if thumb.engaged(self):
            far["thumb"] = False  # the thumb lying across the palm crosses the others' angles
        sgn = self._order_sign
        for i, k in enumerate(FIVE):
            if k not in proposals or not far[k] or proposals[k].rim:
                # (a rim candidate is the thumb lying across the palm: it crosses the others' angles)
                continue
            if self._order_home(k, proposals[k], palm):
                continue
            for j in (i - 1, i + 1):
                if 0 <= j < 5 and far[FIVE[j]]:
                    # along the order, i before j means sgn*rel[i] > sgn*rel[j]
                    if (sgn * (rel[k] - rel[FIVE[j]])) * (j - i) < 0:
                        proposals.pop(k, None)
                        break

    def _open_place(self, name: str, palm: np.ndarray) -> np.ndarray:
        """Where the open hand had finger ``name``'s tip, relative to the palm centre ``palm`` (2,) px
        and turned with the hand (``_turn_est``): its home for ``order_home_r``."""
        return palm + _rot(self.hand.tips[name] - self.hand.palm_centre, self._turn_est)

    def _home_clear(self, cost: np.ndarray, C: np.ndarray, preds: dict, palm: np.ndarray) -> None:
        """``order_home_clear`` (refined): in place, ``cost[i, j]`` = BIG for a lost finger
        ``TRACKED[i]`` and a candidate ``C[j]`` ((M, 2) px) within ``order_home_r`` tip radii of the
        prediction of another finger (not the thumb, not lost, not folded) measured last frame
        whose prediction lies within ``order_home_r`` of its own open-hand place (turned with the
        hand, relative to the palm centre ``palm``): that candidate is the holder's own tip."""
        lim = self.cfg.order_home_r * self.hand.radius
        lost = [i for i, k in enumerate(TRACKED) if self.finger_lost[k]]
        if not lost or not len(C):
            return
        held = []
        for k in TRACKED:
            if k == "thumb" or self.finger_lost[k] or self.folded.get(k) or self.missed.get(k, 1) > 0:
                continue
            if math.hypot(*(preds[k] - self._open_place(k, palm))) <= lim:
                held.append(preds[k])
        if not held:
            return
        d = np.linalg.norm(C[:, None, :] - np.array(held)[None, :, :], axis=2).min(axis=1)
        for i in lost:
            cost[i, d < lim] = BIG

    def _order_home(self, name: str, c: Candidate, palm: np.ndarray) -> bool:
        """Is proposal ``c`` at finger ``name``'s own open-hand place (``order_home_r``, refined)?
        Within ``order_home_r`` tip radii of where the open hand had the tip (relative to the palm
        centre, turned with the hand) and pointing within 40 deg of the open hand's direction, it
        is that finger's extended tip, not a neighbour swapped in: `_check_order` keeps it and
        drops only the neighbour that crossed it (a thumb folded across the palm)."""
        cfg = self.cfg
        if cfg.order_home_r <= 0 or not self._more_dark or name == "thumb" or self.folded.get(name):
            return False
        if math.hypot(*(c.uv - self._open_place(name, palm))) > cfg.order_home_r * self.hand.radius:
            return False
        d_open = _rot(self.hand.directions[name], self._turn_est)
        return float(c.direction @ d_open) >= math.cos(math.radians(40.0))

    def _palm_box(self, centre: np.ndarray, grow: float = 0.0) -> Window:
        """The box of the palm template around palm centre ``centre``: from 0.4 palm radii above
        it to 1.6 below (the lower palm and the wrist, which folding fingers do not cover), 1.4
        radii either side; ``grow`` px more on every side (the search). Image axes: the hand is
        upright at set-up (fig. 2)."""
        rho = self.hand.palm_radius
        h, w = self._shape
        x0 = int(math.floor(centre[0] - 1.4 * rho - grow))
        x1 = int(math.ceil(centre[0] + 1.4 * rho + grow)) + 1
        y0 = int(math.floor(centre[1] - 0.4 * rho - grow))
        y1 = int(math.ceil(centre[1] + 1.6 * rho + grow)) + 1
        return (max(0, x0), max(0, y0), min(w, x1), min(h, y1))

    def _grid_box(self, box: Window) -> Window:
        """``box`` widened to start and end on multiples of the palm silhouette's step k px
        (``palm_match_grid``): every k x k block the resampling averages is then the same image
        block whatever the prediction was, as long as the box covers it. At the image's right or
        bottom edge the box ends there (a partial last block)."""
        k = int(round(1.0 / self._palm_scale()))
        h, w = self._shape
        x0, y0 = (box[0] // k) * k, (box[1] // k) * k
        x1, y1 = -(-box[2] // k) * k, -(-box[3] // k) * k
        return (x0, y0, min(w, x1), min(h, y1))

    def _palm_scale(self) -> float:
        rho = self.hand.palm_radius
        if self.cfg.palm_match_grid:  # a whole number of px a sample (palm_match_grid)
            return 1.0 / max(1, math.ceil(rho / 16.0))
        return min(1.0, 16.0 / rho)  # the silhouette at ~16 px per palm radius is plenty

    def _palm_template(self, image) -> tuple[np.ndarray, np.ndarray] | None:
        """The hand mask of the lower palm and wrist at set-up, resampled (``refined``:
        :meth:`_match_palm`); None where the box leaves the image."""
        c = self.hand.palm_centre
        box = self._palm_box(c)
        full = self._palm_box(c, 0.0)
        rho = self.hand.palm_radius
        if box[2] - box[0] < 2.8 * rho or box[3] - box[1] < 2.0 * rho or full != box:
            return None
        m, sx, sy = self._palm_mask(image, box)
        if m.mean() < 0.2:
            return None
        # where the palm centre falls in the template, px of the resampled image
        return m, np.array([(c[0] - box[0] + 0.5) * sx - 0.5, (c[1] - box[1] + 0.5) * sy - 0.5])

    def _palm_mask(self, image, box: Window) -> tuple[np.ndarray, float, float]:
        """The hand mask in ``box``, float in [0, 1], resampled by :meth:`_palm_scale`; and the
        scales (x, y) actually applied."""
        f = self._palm_scale()
        m = fastmask.palm_mask_f32(image, self.bg, box, self.hand.polarity)  # (hand_mask / 255 as float32)
        w, h = max(1, int(round(m.shape[1] * f))), max(1, int(round(m.shape[0] * f)))
        if f < 0.999:
            m = cv2.resize(m, (w, h), interpolation=cv2.INTER_AREA)
        return m, m.shape[1] / max(1, box[2] - box[0]), m.shape[0] / max(1, box[3] - box[1])

    def _match_palm(self, image, centre: np.ndarray) -> np.ndarray | None:
        """Palm centre px (``refined``, ``palm_match``): where the set-up silhouette of the lower
        palm and wrist matches the hand mask best (normalized correlation, translation only,
        sub-pixel), searched ``palm_search_r`` palm radii around ``centre``. The distance
        transform's plateau (:meth:`_measure_palm`) is flat along a palm that runs into the wrist,
        so its centre wandered by up to 0.5 palm radii from frame to frame as fingers folded over
        the palm. None (the plateau is used then) when the match is poor."""
        tpl, at = self._palm_tpl
        rho = self.hand.palm_radius
        grow = self.cfg.palm_search_r * rho
        box = self._palm_box(centre, grow)
        if self.cfg.palm_match_grid:
            box = self._grid_box(box)
        if box[2] - box[0] < 2 or box[3] - box[1] < 2:
            return None  # the palm predicted off the image (a crash in cv2.resize otherwise)
        m, sx, sy = self._palm_mask(image, box)
        if m.shape[0] < tpl.shape[0] + 2 or m.shape[1] < tpl.shape[1] + 2:
            return None
        resp = cv2.matchTemplate(m, tpl, cv2.TM_CCOEFF_NORMED)
        _, mx, _, loc = cv2.minMaxLoc(resp)
        if mx < self.cfg.palm_match_score:
            return None
        x, y = float(loc[0]), float(loc[1])
        if 0 < loc[0] < resp.shape[1] - 1 and 0 < loc[1] < resp.shape[0] - 1:
            x += _parabola(resp[loc[1], loc[0] - 1], mx, resp[loc[1], loc[0] + 1])
            y += _parabola(resp[loc[1] - 1, loc[0]], mx, resp[loc[1] + 1, loc[0]])
        return np.array([box[0] + (x + at[0] + 0.5) / sx - 0.5, box[1] + (y + at[1] + 0.5) / sy - 0.5])

    def _measure_palm(self, image, centre: np.ndarray) -> np.ndarray | None:
        """Palm centre px: maximum of the hand mask's distance transform near ``centre``."""
        rho = self.hand.palm_radius
        half = 1.5 * rho
        h, w = self._shape
        x0, y0 = int(max(0, centre[0] - half)), int(max(0, centre[1] - half))
        x1, y1 = int(min(w, centre[0] + half + 1)), int(min(h, centre[1] + half + 1))
        if x1 - x0 < 8 or y1 - y0 < 8:
            return None
        m = hand_mask(image, self.bg, (x0, y0, x1, y1), self.hand.polarity)
        f = 1.0
        if rho > 24:  # the palm is big: a coarser mask is plenty and faster
            f = 24.0 / rho
            m = cv2.resize(m, None, fx=f, fy=f, interpolation=cv2.INTER_NEAREST)
        # a dark frame around the crop: the arm and fingers cut by it must not look wider than the palm
        m = cv2.copyMakeBorder(m, 1, 1, 1, 1, cv2.BORDER_CONSTANT, value=0)
        dt = cv2.distanceTransform(m, cv2.DIST_L2, 3)[1:-1, 1:-1]
        top = float(dt.max())
        if top < 0.5 * rho * f:
            return None
        # the centroid of the distance transform's plateau: the argmax alone wanders along it
        ys, xs = np.nonzero(dt >= 0.9 * top)
        j, i = float(xs.mean()), float(ys.mean())
        return np.array([x0 + (j + 0.5) / f - 0.5, y0 + (i + 0.5) / f - 0.5])
