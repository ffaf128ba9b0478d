"""Session 14's equal-output speed-ups, each behind a one-element list that the code reads
(``[True]``: on). Tests and ``benchmarks`` switch them off to compare the replaced path with the
new one on the same frames in one process (the same outputs; thread CPU in lockstep).

* ``fused_edges`` (:data:`handmimic.vision.fastmatch._FUSED`): extract's profile lines sampled
  inside the compiled edge kernels (:func:`handmimic.vision.fastmatch._line_samples`).
* ``normed_planes`` (:data:`handmimic.vision.fastmatch._PLANES`): match_stack's normalisation
  one template's response plane at a time, in memory order (the template loop innermost strode
  across the planes).
* ``ccorr_dft`` (:data:`handmimic.vision.fastmatch._DFT`): match_stack's TM_CCORR responses from
  one image DFT shared by the templates and the templates' spectra kept, where cv2 would run its
  own crossCorr (:func:`handmimic.vision.fastmatch._ccorr_dft`).
* ``rim_greedy`` (:data:`handmimic.vision.extract._GREEDY`): ``Extractor.rim_tips``' peak loop
  without its rim test in one compiled loop (:func:`handmimic.vision.fastmatch.greedy_peaks`).
"""

from __future__ import annotations

from handmimic.vision import extract, fastmatch, speedswitch

SWITCHES: dict[str, list] = {
    "fused_edges": fastmatch._FUSED,
    "rim_greedy": extract._GREEDY,
    "normed_planes": fastmatch._PLANES,
    "ccorr_dft": fastmatch._DFT,
}

DEFAULTS, use, restore = speedswitch.switches(SWITCHES)  # (the states as shipped; use(on, names); restore())
