"""Thread CPU ms/frame of named steps of the default pipeline (session 20: where the ik and track_right
stages' time goes), inclusive, a re-entered call counted once; the left and right trackers' own
``update`` apart (update.L / update.R: the track_right stage is the right tracker plus the pair rules
that run after it, thumb_refind_stereo, fold_column, ...).

    .venv/bin/python benchmarks/bench_steps.py SEQDIR... [module:attr ...]

``module:attr`` adds a function to the list (``handmimic.hand.thumb_hidden:_posterior``,
``handmimic.hand.ik:HandSolver._fold_inset``). The first sequence is run once untimed (numba caches,
imports). Thread CPU still grows with the machine's load (shared caches): compare trees alternately
or use bench_lockstep.py for a ratio.
"""
import sys, time, functools, importlib
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
import cv2; cv2.setNumThreads(1)
from handmimic.io.sequence import Sequence
from handmimic.pipeline import Pipeline
from handmimic.robot.description import RobotDescription
from handmimic.robot.mapping import RobotMapper
mapper = RobotMapper(RobotDescription.load("disthand"))
acc = {}; cnt = {}
def wrap(modname, attr):
    mod = importlib.import_module(modname)
    owner = mod
    parts = attr.split(".")
    for p in parts[:-1]: owner = getattr(owner, p)
    f = getattr(owner, parts[-1]); label = modname.split(".")[-1] + "." + attr; inside = [False]
    @functools.wraps(f)
    def w(*a, **k):
        if inside[0]: return f(*a, **k)
        inside[0] = True; t = time.thread_time()
        try: return f(*a, **k)
        finally:
            acc[label] = acc.get(label, 0.0) + time.thread_time() - t; cnt[label] = cnt.get(label, 0) + 1
            inside[0] = False
    if isinstance(owner, type) and isinstance(owner.__dict__.get(parts[-1]), staticmethod):
        w = staticmethod(w)
    setattr(owner, parts[-1], w)
T = [("handmimic.pipeline", "Pipeline.process"), ("handmimic.pipeline", "Pipeline._solve_stereo"),
     ("handmimic.pipeline", "Pipeline._thumb_posteriors"), ("handmimic.pipeline", "Pipeline._rays"),
     ("handmimic.pipeline", "Pipeline._make_solver"),
     ("handmimic.hand.fist_forearm", "apply"), ("handmimic.hand.fist_forearm", "forearm_axis"),
     ("handmimic.hand.fist_forearm", "_masks"),
     ("handmimic.hand.fist_palm", "apply"),
     ("handmimic.hand.thumb_hidden", "apply"), ("handmimic.hand.thumb_fold", "apply"), ("handmimic.hand.thumb_depth", "apply"),
     ("handmimic.hand.ik", "HandSolver.solve"), ("handmimic.hand.palm", "MapPalm.update"),
     ("handmimic.vision.thumb", "stereo_pick"), ("handmimic.vision.fold_cross", "hold"), ("handmimic.vision.fold_cross", "repick"),
     ("handmimic.vision.fold_id", "check"), ("handmimic.vision.fold_agree", "apply"), ("handmimic.vision.fold_column", "check"),
     ("handmimic.vision.fold_distal", "apply"), ("handmimic.vision.fold_end", "apply"), ("handmimic.vision.fold_line", "apply"),
     ("handmimic.vision.thumb_refind_stereo", "apply"), ("handmimic.vision.thumb_unreach", "apply"),
     ("handmimic.vision.stereo", "StereoMatcher.match"), ("handmimic.hand.fold_relax", "relax"),
     ]
extra = [a for a in sys.argv[1:] if ":" in a]
for e in extra: m, a = e.split(":"); T.append((m, a))
for m, a in T:
    try: wrap(m, a)
    except AttributeError as ex: print("skip", m, a, ex)
import handmimic.vision.tracker as _TRK
_ou = _TRK.FingertipTracker.update
_par = [0]
def _upd(self, *a, **k):
    lab = "update.L" if _par[0] % 2 == 0 else "update.R"; _par[0] += 1
    t = time.thread_time()
    try: return _ou(self, *a, **k)
    finally:
        acc[lab] = acc.get(lab, 0.0) + time.thread_time() - t; cnt[lab] = cnt.get(lab, 0) + 1
_TRK.FingertipTracker.update = _upd
dirs = [a for a in sys.argv[1:] if ":" not in a]
if not dirs or any(a in ("-h", "--help") for a in dirs):
    print(__doc__); sys.exit(0 if dirs else 2)
from handmimic.errors import HandmimicError
try: data = [(Sequence.open(d), d) for d in dirs]
except HandmimicError as ex: print(f"bench_steps: {ex}", file=sys.stderr); sys.exit(1)
w = Pipeline(data[0][0].rig, None, mapper=mapper)
for f in data[0][0].frames(): w.process(f)
acc.clear(); cnt.clear()
n = 0; st = {}
for s, d in data:
    p = Pipeline(s.rig, None, mapper=mapper)
    for f in s.frames():
        r = p.process(f); n += 1
        for k, v in r.stage_ms.items(): st[k] = st.get(k, 0) + v
print("frames", n, "stage wall ms:", {k: round(v / n, 3) for k, v in st.items()})
for k, v in sorted(acc.items(), key=lambda kv: -kv[1]):
    print(f"{k:40s} {1e3 * v / n:8.3f} ms/frame  calls {cnt[k]}")
