"""Ground-truth stereo renderer of a human hand and the paper's 17 standard movements."""
