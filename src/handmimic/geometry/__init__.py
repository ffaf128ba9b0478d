"""Camera and rig model: a thin layer over OpenCV (projection, epipolar geometry, triangulation)."""
