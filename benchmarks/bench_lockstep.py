"""Equal-output speed-ups in lockstep (session 14): two default pipelines on the same frames in one
process, the :mod:`handmimic.vision.speed14` switches named (comma list, ``all``, or ``none`` for
the harness's own A/B asymmetry) off in A and on in B, the calls alternated (A then B on even
frames, B then A on odd; the creation order swapped every pass); inclusive thread CPU ms/frame
per stage for each, and the records (2-D points of both trackers, 3-D points, joints, states,
sources) compared A against B.

    .venv/bin/python benchmarks/bench_lockstep.py SWITCHES PASSES SEQDIR... [--a FILE] [--b FILE]

``--a`` / ``--b`` (session 24): A's / B's pipeline built from that settings file (as ``track
--config``; ``speed: fast`` picks a preset of handmimic/speed_presets.py) instead of the defaults:
the CPU ratio of two settings on the same frames, in lockstep (``none`` for the switches).

Session 14's note: with ``none`` B's solve_stereo reads 0.4-0.6 ms/frame above A's (identical
code; not understood): compare the tracker rows, or B/A against the ``none`` run's.
"""
import sys, time, functools
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
import cv2; cv2.setNumThreads(1)
from handmimic.io.sequence import Sequence
from handmimic.pipeline import Pipeline
from handmimic.robot.description import RobotDescription
from handmimic.robot.mapping import RobotMapper
from handmimic.vision.tracker import FingertipTracker
from handmimic.vision import fastmatch, extract
import handmimic.vision.speed14 as sp  # the switches
import handmimic.vision.speed15 as sp15
import handmimic.vision.speed16 as sp16
import handmimic.vision.speed17 as sp17
import handmimic.vision.speed18 as sp18
import handmimic.vision.speed19 as sp19
import handmimic.vision.speed20 as sp20
import handmimic.vision.speed21 as sp21
import handmimic.vision.speed22 as sp22
sp.SWITCHES = {**sp.SWITCHES, **sp15.SWITCHES, **sp16.SWITCHES, **sp17.SWITCHES,
               **sp18.SWITCHES, **sp19.SWITCHES, **sp20.SWITCHES, **sp21.SWITCHES,
               **sp22.SWITCHES}  # (sessions 15-22's beside 14's)
_cfg = {"A": None, "B": None}
for _lab in ("a", "b"):  # (session 24) --a FILE / --b FILE: that side's settings
    if f"--{_lab}" in sys.argv:
        _i = sys.argv.index(f"--{_lab}")
        from handmimic.commands.track import _load_config
        from handmimic.pipeline import PipelineConfig
        _cfg[_lab.upper()] = PipelineConfig.from_dict(_load_config(sys.argv[_i + 1]))
        del sys.argv[_i:_i + 2]
if len(sys.argv) < 4 or not sys.argv[2].isdigit():
    sys.exit("usage: bench_lockstep.py SWITCHES PASSES SEQDIR...  (SWITCHES: a comma list of "
             + ", ".join(sp.SWITCHES) + "; all; none)")
names = sys.argv[1]; reps = int(sys.argv[2]); dirs = sys.argv[3:]
sw = list(sp.SWITCHES) if names == "all" else [] if names == "none" else names.split(",")
FingertipTracker()
acc = {"A": {}, "B": {}}; cur = ["A"]
def wrap(owner, name, label):
    f = getattr(owner, name)
    inside = {}

    @functools.wraps(f)
    def w(*a, **k):
        if inside.get(label):  # (re-entered: counted once, by the outer call)
            return f(*a, **k)
        inside[label] = True
        t = time.thread_time()
        try:
            return f(*a, **k)
        finally:
            d = acc[cur[0]]; d[label] = d.get(label, 0.0) + time.thread_time() - t
            inside[label] = False
    setattr(owner, name, w)


wrap(Pipeline, "process", "process")
wrap(FingertipTracker, "update", "tracker")
wrap(Pipeline, "_solve_stereo", "solve_stereo")
wrap(Pipeline, "_flatten", "flatten")  # (grey_wall_flat: the wall frames' mask, session 16)
wrap(extract.Extractor, "rim_tips", "rim_tips")
wrap(extract.Extractor, "rim_responses", "rim_responses")
wrap(extract.Extractor, "refine", "refine")
wrap(extract.Extractor, "_candidate", "_candidate")
wrap(extract.Extractor, "extract_crop", "extract_crop")
wrap(fastmatch, "match_stack", "match_stack")
from handmimic.hand import thumb_hidden, thumb_depth
from handmimic.vision import thumb_refind_stereo
from handmimic.vision.stereo import StereoMatcher
wrap(thumb_hidden, "apply", "thumb_hidden")
wrap(thumb_depth, "apply", "thumb_depth")
wrap(thumb_refind_stereo, "apply", "thumb_refind_stereo")
from handmimic.vision import thumb_refind
wrap(thumb_refind, "trigger_caps", "trigger_caps")  # (session 17: precheck_skip)
wrap(thumb_refind, "_cannot_fire", "cannot_fire")
wrap(StereoMatcher, "match", "stereo.match")
from handmimic.hand import fist_forearm  # (session 20: the ik stage's steps)
wrap(fist_forearm, "apply", "fist_forearm")
wrap(Pipeline, "_thumb_posteriors", "thumb_posteriors")
from handmimic.hand.ik import HandSolver
wrap(HandSolver, "solve", "HandSolver.solve")
wrap(HandSolver, "_solve_fold_stereo", "fold_stereo")  # (session 21: speed21's fold_search)
wrap(Pipeline, "_rays", "rays")  # (session 21: rays_cache)
def setsw(on):
    for s in sw: sp.SWITCHES[s][0] = on
mapper = RobotMapper(RobotDescription.load("disthand"))
seqs = [(d, Sequence.open(d)) for d in dirs]
frames = {d: list(s.frames()) for d, s in seqs}
nfr = 0; worst = 0.0; struct = 0; worst2d = 0.0; worstj = 0.0; ndiff = 0
def cmp(a, b):
    global worst, struct
    if ((a is None) != (b is None) or isinstance(a, dict) != isinstance(b, dict)
            or isinstance(a, (list, tuple)) != isinstance(b, (list, tuple))):
        struct += 1; return  # (a point found in one run, None in the other: settings that differ)
    if isinstance(a, dict):
        if set(a) != set(b): struct += 1; return
        for k in a: cmp(a[k], b[k])
    elif isinstance(a, (list, tuple)):
        if len(a) != len(b): struct += 1; return
        for x, y in zip(a, b): cmp(x, y)
    elif isinstance(a, float):
        if not (a == b or (a != a and b != b)): worst = max(worst, abs(a - b))
    elif a != b: struct += 1
for r in range(reps):
    for d, s in seqs:
        if r % 2 == 0:  # (the creation order swapped every pass: a harness asymmetry cancels)
            pa = Pipeline(s.rig, _cfg["A"], mapper=mapper); pb = Pipeline(s.rig, _cfg["B"], mapper=mapper)
        else:
            pb = Pipeline(s.rig, _cfg["B"], mapper=mapper); pa = Pipeline(s.rig, _cfg["A"], mapper=mapper)
        for i, f in enumerate(frames[d]):
            order = (("A", pa, False), ("B", pb, True)) if i % 2 == 0 else (("B", pb, True), ("A", pa, False))
            out = {}
            for lab, p, on in order:
                setsw(on); cur[0] = lab
                res = p.process(f)
                out[lab] = (res.record, res.left and res.left.points, res.right and res.right.points)
            if r == 0:
                w0 = worst; worst = 0.0
                cmp(out["A"][1:], out["B"][1:])  # the two trackers' 2-D points alone (session 15)
                worst2d = max(worst2d, worst); worst = max(w0, worst)
                w0 = worst; worst = 0.0; s0 = struct
                cmp(out["A"][0]["human"], out["B"][0]["human"])  # the human joints alone (session 20)
                worstj = max(worstj, worst); worst = max(w0, worst); struct = s0
                w0 = worst; worst = 0.0; s0 = struct
                cmp(out["A"][0], out["B"][0])
                ndiff += worst > 0 or struct > s0; worst = max(w0, worst)
        nfr += len(frames[d])
setsw(True)
for lab in "AB":
    print(lab, " ".join(f"{k} {1e3 * v / nfr:.2f}" for k, v in sorted(acc[lab].items())))
pa_, pb_ = acc["A"]["process"], acc["B"]["process"]
print(f"frames {nfr} ({reps} passes), switches {sw}: process B/A {pb_ / pa_:.4f}; records: structural diffs {struct}, max float diff {worst:.3g} (2-D points {worst2d:.3g}, joints {worstj:.3g}); frames whose records differ {ndiff}")
