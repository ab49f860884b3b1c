#!/usr/bin/env python3
"""Where the blends of two styles' takes that `crbm train --blend-takes` adds lie between their
takes (docs/motion.md, "Blends of two styles' takes for training"; docs/quality.md, 2026-12-25,
afternoon).

The takes are loaded as `crbm train --data` loads them (with the given feature scale and root
velocity), `Dataset.blends()` gives the library's blends, and each blend goes back to a clip
through the data's pipeline. Printed per pair of styles: the two takes it blends, their root
speeds and the blend's (`crbm.measure`, the skeleton's units per second), where the blend's speed
lies on the way from the first take's to the second's (0.5: halfway; not printed when the two
speeds are within 5% of each other), and the foot skate of the three.

    PYTHONPATH=build/python python3 bench/blend_takes.py [--feature-scale unit|kinematic] [--root-velocity root|foot] TAKE.bvh...
"""
import argparse
import sys

import crbm


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("takes", nargs="+", help="labelled BVH takes, as crbm train --data takes them")
    ap.add_argument("--feature-scale", default="kinematic", choices=["unit", "kinematic"])
    ap.add_argument("--root-velocity", default="root", choices=["root", "foot"])
    args = ap.parse_args()
    try:
        data = crbm.load_data(args.takes, feature_scale=args.feature_scale, root_velocity=args.root_velocity)
        blends = data.blends()
    except (crbm.Error, FileNotFoundError) as e:
        sys.exit("blend_takes.py: %s" % e)
    motions = dict(zip(data.takes, data.motions))
    frame_time = data.motions[0].frame_time * data.pipeline.downsample
    print("| blend | frames | speed a, b | blend's speed | on the way from a to b | skate a, b | blend's skate |")
    print("|---|---|---|---|---|---|---|")
    positions = []
    for name, features, _labels in blends:
        a, b = name[len("blend "):].split(" + ")
        clip = data.pipeline.from_features(features, frame_time=frame_time)
        ma, mb, mc = (crbm.measure(m) for m in (motions[a], motions[b], clip))
        va, vb, v = ma["root_speed"], mb["root_speed"], mc["root_speed"]
        where = ""
        if abs(va - vb) > 0.05 * max(va, vb):
            where = "%.2f" % ((v - va) / (vb - va))
            positions.append((v - va) / (vb - va))
        print("| %s + %s | %d | %.1f, %.1f | %.1f | %s | %.2f, %.2f | %.2f |" % (
            a, b, len(features), va, vb, v, where, ma["foot_skate"], mb["foot_skate"], mc["foot_skate"]))
    if positions:
        positions.sort()
        print("\n%d blends; of the %d whose takes' speeds differ by more than 5%%, the blend lies %.2f-%.2f of the way "
              "(median %.2f)" % (len(blends), len(positions), positions[0], positions[-1],
                                 positions[len(positions) // 2]))


if __name__ == "__main__":
    main()
