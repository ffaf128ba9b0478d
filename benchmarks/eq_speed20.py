"""Session 20's equality check of vision/speed20.py: the default pipeline (speed20's switches on) on
sequences, every ``fist_forearm.forearm_axis`` and ``thumb_hidden._uncovered_cost`` call replayed with
its switch off on the same inputs and compared bit for bit (one pipeline, one process: no harness
asymmetry, unlike two pipelines in lockstep).

    .venv/bin/python benchmarks/eq_speed20.py SEQDIR...

Prints the running counts after each sequence (axis: calls, axis_none: None answers, axis_bad: calls
that differ; cost: calls, cost_bad, cost_elems: postures compared).
"""
import sys
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
import numpy as np, cv2; cv2.setNumThreads(1)
from handmimic.io.sequence import Sequence
from handmimic.pipeline import Pipeline
from handmimic.hand import fist_forearm, thumb_hidden
st = {"axis": 0, "axis_none": 0, "axis_bad": 0, "cost": 0, "cost_bad": 0, "cost_elems": 0}
oa, oc = fist_forearm.forearm_axis, thumb_hidden._uncovered_cost
def axis(images, masks, rig, pose, params, min_edge=6):
    got = oa(images, masks, rig, pose, params, min_edge)
    fist_forearm._LEAN[0] = False
    want = oa(images, masks, rig, pose, params, min_edge)
    fist_forearm._LEAN[0] = True
    st["axis"] += 1; st["axis_none"] += want is None
    st["axis_bad"] += not ((got is None and want is None) or (got is not None and want is not None and np.array_equal(got, want)))
    return got
def cost(tips, cam, occ_s, r_tip):
    got = oc(tips, cam, occ_s, r_tip)
    thumb_hidden._TAIL[0] = False
    want = oc(tips, cam, occ_s, r_tip)
    thumb_hidden._TAIL[0] = True
    st["cost"] += 1; st["cost_elems"] += got.size; st["cost_bad"] += not np.array_equal(got, want, equal_nan=True)
    return got
fist_forearm.forearm_axis = axis; thumb_hidden._uncovered_cost = cost
n = 0
for d in sys.argv[1:]:
    s = Sequence.open(d); p = Pipeline(s.rig, None)
    for f in s.frames(): p.process(f); n += 1
    print(d, st, flush=True)
print("frames", n, st)
