"""Session 22's equality check of vision/speed22.py: the default pipeline (every speed22 switch on) on
sequences, every ``fastarea.resize_area`` call (``Extractor.extract_crop``'s window shrink, speed22
``area_resize``) computed again by ``cv2.resize(..., INTER_AREA)`` on the same window, every
``fastmatch.match_stack`` call again with ``normed_select`` off and every ``fastmatch.greedy_peaks`` call
again with ``greedy_planes`` off, compared bit for bit (one pipeline, one process).

    .venv/bin/python benchmarks/eq_speed22.py SEQDIR...

Prints the running counts after each sequence (area: resize_area calls, area_fast: those the compiled
loop answered, area_bad: calls whose pixels differ from cv2's; stack / stack_bad: match_stack calls and
those whose responses differ; greedy / greedy_bad: greedy_peaks calls and those whose peaks differ).
"""
import sys
from pathlib import Path
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))
import numpy as np, cv2; cv2.setNumThreads(1)
from handmimic.io.sequence import Sequence
from handmimic.pipeline import Pipeline
from handmimic.vision import fastarea, speed22
speed22.use(True)
st = {"area": 0, "area_fast": 0, "area_bad": 0, "stack": 0, "stack_bad": 0, "greedy": 0, "greedy_bad": 0}
_orig = fastarea.resize_area
_oarea = fastarea._area
_hit = [0]


def area(*a, **k):
    _hit[0] += 1
    return _oarea(*a, **k)


fastarea._area = area


def resize_area(img, fx, fy):
    h0 = _hit[0]
    got = _orig(img, fx, fy)
    want = cv2.resize(img, None, fx=fx, fy=fy, interpolation=cv2.INTER_AREA)
    st["area"] += 1; st["area_fast"] += _hit[0] > h0
    st["area_bad"] += not (got.dtype == want.dtype and got.shape == want.shape and np.array_equal(got, want))
    return got


fastarea.resize_area = resize_area
from handmimic.vision import fastmatch
_ostack, _ogreedy = fastmatch.match_stack, fastmatch.greedy_peaks


def match_stack(img, templates, out=None):
    got = _ostack(img, templates, out)
    fastmatch._SELECT[0] = False
    want = _ostack(img, templates)
    fastmatch._SELECT[0] = True
    st["stack"] += 1; st["stack_bad"] += not (got.shape == want.shape and np.array_equal(got.view(np.uint32), want.view(np.uint32)))
    return got


def greedy_peaks(resps, k, min_score, sup):
    got = _ogreedy(resps, k, min_score, sup)
    fastmatch._GREEDY_PLANES[0] = False
    want = _ogreedy(resps, k, min_score, sup)
    fastmatch._GREEDY_PLANES[0] = True
    st["greedy"] += 1; st["greedy_bad"] += got != want
    return got


fastmatch.match_stack, fastmatch.greedy_peaks = match_stack, greedy_peaks
for d in sys.argv[1:]:
    s = Sequence.open(d)
    p = Pipeline(s.rig, None)
    n = 0
    for f in s.frames():
        p.process(f); n += 1
    print(d, n, "frames", st, flush=True)
