"""Bar chart of the ratios `tools/bench/speed.sh` printed, each beside the ratio issue 22 asked.

    tools/bench/speed.sh > speed.log
    PYTHON_WITH_MATPLOTLIB tools/bench/chart.py speed.log docs/images/speed-ratios.png

Reads the log's ratio lines (nothing is typed in by hand) and draws one bar per ratio, on a
log scale, with the target as a tick: green where it is met, orange where it is not.
"""

import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def ratios(log):
    """(label, measured, target) for every ratio of the log that has a target."""
    out = []

    def find(pattern):
        m = re.search(pattern, log, re.M)
        return float(m.group(1)) if m else None

    r = find(r"^ratio_gasvdb_over_simdnoise\s+([\d.]+)")
    if r is not None:
        out.append(("bake, 1 thread\n÷ simdnoise fbm_3d", r, 5.0))
    ours = find(r"^gasvdb 256³ 2 threads\s+([\d.]+) M")
    blender = find(r"^Blender Volume Cube 256³\s+([\d.]+) M")
    if ours and blender:
        out.append(("bake 256³, 2 threads\n÷ Blender Volume Cube", ours / blender, 100.0))
    r = find(r"ratio vdb_render / gasvdb traced: ([\d.]+)×")
    if r is not None:
        out.append(("render, traced\nvdb_render ÷ gasvdb", r, 4.0))
    r = find(r"vdb_render / gasvdb tables: ([\d.]+)×")
    if r is not None:
        out.append(("render, tables\nvdb_render ÷ gasvdb", r, 30.0))
    m = re.search(r"^whole bake of the 256³ cube \(blosc\) ([\d.]+) s, pyopenvdb write alone ([\d.]+) s", log, re.M)
    if m:
        out.append(("pyopenvdb write alone\n÷ gasvdb whole bake", float(m.group(2)) / float(m.group(1)), 1 / 1.5))
    tables = [float(x) for x in re.findall(r"^\S+\s+density [\d.]+ s, tables [\d.]+ s \(\d+³\), ([\d.]+)× the density", log, re.M)]
    if tables:
        out.append(("density ÷ tables,\nworst preset", 1.0 / max(tables), 1.0))
    return out


def main():
    log = open(sys.argv[1], encoding="utf-8").read()
    rows = ratios(log)
    if not rows:
        sys.exit("no ratios in the log")
    fig, ax = plt.subplots(figsize=(8, 0.75 * len(rows) + 1.2), dpi=110)
    for i, (label, value, target) in enumerate(rows):
        ax.barh(i, value, color="#3a9d5d" if value >= target else "#e0892b")
        ax.plot([target, target], [i - 0.42, i + 0.42], color="black", lw=2)
        ax.text(max(value, target) * 1.15, i, f"{value:.3g}× (asked {target:.3g}×)", va="center", fontsize=9)
    ax.set_yticks(range(len(rows)))
    ax.set_yticklabels([r[0] for r in rows], fontsize=9)
    ax.set_xscale("log")
    ax.set_xlim(min(min(r[1], r[2]) for r in rows) / 2, max(max(r[1], r[2]) for r in rows) * 30)
    ax.invert_yaxis()
    ax.set_xlabel("ratio, higher is better for gasvdb (black tick: the target)")
    ax.set_title("tools/bench/speed.sh, one run on a 2-core machine")
    fig.tight_layout()
    fig.savefig(sys.argv[2])


if __name__ == "__main__":
    main()
