#!/usr/bin/env python3
"""What `crbm demo` does, from Python: train a small FCRBM on the built-in gaits (or --data, a
folder of labelled BVH takes), generate every style, a 50/50 blend and a transition, and write the
BVH files and a viewer page.

    PYTHONPATH=build/python python3 examples/python/style_walk.py        # then open crbm-py-demo/viewer.html
"""
import argparse
import os

import crbm


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", help="a folder of labelled BVH takes (default: the built-in gaits)")
    parser.add_argument("-o", "--output", default="crbm-py-demo", help="output folder (crbm-py-demo)")
    parser.add_argument("--epochs", type=int, default=100, help="training epochs (100)")
    parser.add_argument("--frames", type=int, default=300, help="frames per generated clip (300)")
    parser.add_argument("--backend", help="cpu or opencl (default: CRBM_BACKEND)")
    args = parser.parse_args()

    data = crbm.load_data([args.data]) if args.data else crbm.synthetic_gaits()
    if not data.styles:
        parser.error("the takes in %s need style labels (a labels.csv beside them)" % args.data)
    print("crbm %s on %s: %d takes in %d styles" % (crbm.__version__, crbm.info(args.backend)["backend"], len(data),
                                                   len(data.styles)))
    model = crbm.train(data, preset="quick", epochs=args.epochs, backend=args.backend)
    os.makedirs(args.output, exist_ok=True)
    model.save(os.path.join(args.output, "demo.crbm"))

    a, b = data.styles[0], data.styles[min(2, len(data.styles) - 1)]
    requests = [(style, dict(style=style)) for style in model.styles]
    requests.append(("blend_%s_%s" % (a, b), dict(blend={a: 0.5, b: 0.5})))
    requests.append(("transition_%s_%s" % (a, b), dict(transition=[(a, 0), (b, args.frames // 2)], crossfade=40)))
    clips = []
    for name, labels in requests:
        walk = model.generate(args.frames, **labels)
        crbm.write_bvh(os.path.join(args.output, name + ".bvh"), walk)
        clips.append((name, walk, model.styles, model.labels(args.frames, **labels)))
    viewer = os.path.join(args.output, "viewer.html")
    crbm.write_viewer(viewer, clips, "crbm style_walk.py")
    print("wrote %d BVH files (every style, a 50/50 blend, a transition) and %s" % (len(clips), viewer))


if __name__ == "__main__":
    main()
