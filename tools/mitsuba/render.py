"""Render a Mitsuba 3 scene that `gasvdb export mitsuba` wrote.

    python tools/mitsuba/render.py DIR/scene.xml -o OUT.exr [--spp N] [--variant scalar_rgb]

Needs `pip install mitsuba==3.9.1`. The scalar_rgb variant runs anywhere; llvm_ad_rgb is
faster and needs libLLVM (Debian's libllvm19). Prints the render time.
"""
import argparse
import os
import sys
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--spp", type=int, default=None, help="override the scene's sample count")
    ap.add_argument("--variant", default="scalar_rgb")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    import mitsuba as mi

    mi.set_variant(args.variant)
    out = os.path.abspath(args.output)
    os.chdir(os.path.dirname(os.path.abspath(args.scene)) or ".")
    scene = mi.load_file(os.path.basename(args.scene))
    start = time.perf_counter()
    image = mi.render(scene, spp=args.spp, seed=args.seed) if args.spp else mi.render(scene, seed=args.seed)
    seconds = time.perf_counter() - start
    mi.Bitmap(image).write(out)
    print(f"mitsuba {args.variant}: {seconds:.2f} s -> {out}")


if __name__ == "__main__":
    sys.exit(main())
