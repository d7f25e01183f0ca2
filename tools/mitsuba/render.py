"""Render a Mitsuba 3 scene that `gasvdb export mitsuba` wrote.

    ~/.cache/gasvdb/venv-py311/bin/python tools/mitsuba/render.py DIR/scene.xml -o OUT.exr [--spp N]

Needs `pip install mitsuba==3.9.1` (the venv `bash .ci/run` makes has it). The scalar_rgb variant runs anywhere; llvm_ad_rgb is
faster and needs libLLVM (Debian's libllvm19). Prints the render time.
"""
import argparse
import os
import sys
import time


def main():
    ap = argparse.ArgumentParser(prog="render.py", description=__doc__.splitlines()[0])
    ap.add_argument("scene", help="the scene.xml `gasvdb export mitsuba` wrote")
    ap.add_argument("-o", "--output", required=True, help="the EXR to write")
    ap.add_argument("--spp", type=int, default=None, help="override the scene's sample count")
    ap.add_argument("--variant", default="scalar_rgb", help="Mitsuba variant (default scalar_rgb)")
    ap.add_argument("--seed", type=int, default=0, help="sampler seed (default 0)")
    args = ap.parse_args()
    if not os.path.isfile(args.scene):
        ap.error(f"{args.scene}: no such file (write it with `gasvdb export mitsuba PRESET -o DIR`)")
    try:
        import mitsuba as mi
    except ImportError:
        ap.error("this Python has no mitsuba: use ~/.cache/gasvdb/venv-py311/bin/python (bash .ci/run makes it)")

    mi.set_variant(args.variant)
    out = os.path.abspath(args.output)
    os.chdir(os.path.dirname(os.path.abspath(args.scene)) or ".")
    try:
        scene = mi.load_file(os.path.basename(args.scene))
    except Exception as e:  # Mitsuba raises plain Exceptions with its parser's message
        ap.error(f"{args.scene}: {e}")
    start = time.perf_counter()
    image = mi.render(scene, spp=args.spp, seed=args.seed) if args.spp else mi.render(scene, seed=args.seed)
    seconds = time.perf_counter() - start
    mi.Bitmap(image).write(out)
    print(f"mitsuba {args.variant}: {seconds:.2f} s -> {out}")


if __name__ == "__main__":
    sys.exit(main())
