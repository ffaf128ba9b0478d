"""Per-view vision: preprocessing, templates, fingertip extraction, Kalman tracking, stereo matching (paper §3)."""
