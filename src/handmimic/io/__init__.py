"""Files and frame sources: rig YAML, sequence folders, videos, cameras, track.jsonl."""
