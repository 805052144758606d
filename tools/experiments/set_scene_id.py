#!/usr/bin/env python3
"""Sets the `id` of a DRKL scene file in place: `set_scene_id.py SCENE.json NEW_ID`."""

import json
import sys

if len(sys.argv) != 3:
    sys.exit(__doc__)
path, new_id = sys.argv[1], sys.argv[2]
with open(path) as f:
    scene = json.load(f)
scene["id"] = new_id
with open(path, "w") as f:
    json.dump(scene, f, indent=1)
    f.write("\n")
