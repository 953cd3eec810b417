#!/usr/bin/env python3
"""Charts and reports for `beamcast bench` (run by it when matplotlib is there).

    bench/charts.py RESULTS.json [--out DIR] [--results-md docs/results.md]

Reads one suite's JSON (app/bench_accuracy.cpp writes it) and draws, into
DIR (default: the JSON's folder), PNG and SVG:
  <suite>_pareto_<scene>   per surface: device time against each error metric
                           of docs/spec.md §4, one point per (method, setting),
                           the Pareto front (no point both faster and more
                           accurate) drawn as a step line
  <suite>_fps              frames per second, the slides' table: resolution x
                           beams per pixel, per method and surface
  <suite>_evals            evaluations per pixel per method and surface
  <suite>_work_<scene>     the beam caster's per-pixel work heat map
and <suite>_report.md (tables in words, the charts linked). With
--results-md, also writes that page (docs/results.md): the charts named in
DOCS_CHARTS are copied as PNG into charts/ beside it and shown there, the
others are named with the folder they are drawn into (bench/results/ is not
tracked; `make results` draws them). The stress suite's report says per
method which cases it fails and why.

The models suite (app/bench_models.cpp) draws models_time (per model: time
against image size, beamcast beside the peers) and models_report.md; with
--results-md it replaces only the models section of that page (between the
MODELS_* markers, appended if absent), and the other suites keep that section
when they rewrite the page: one page holds both.
"""
import argparse
import json
import math
import os
import shutil
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
matplotlib.rcParams["svg.fonttype"] = "none"  # text stays text: SVGs a third the size
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

# The charts docs/results.md shows (after the suite's name): one chart of each
# kind, on the surfaces where the methods differ most. The page stays small
# enough to track; every chart is in the results folder.
DOCS_CHARTS = ["pareto_kummer", "pareto_barth", "pareto_torus", "fps", "evals", "work_barth"]

METHOD_COLOURS = {"beam": "#d95f02", "ray": "#1b9e77", "sample": "#7570b3", "analytic": "#e7298a"}
# The error axes of the Pareto charts: (key in "metrics", axis label, scale).
ERROR_AXES = [
    ("missed", "missed pixels", "symlog"),
    ("false_hits", "false-hit pixels", "symlog"),
    ("coverage_error", "coverage error (mean |A - A_ref|)", "log"),
    ("depth_error_p99", "depth error p99 (relative)", "log"),
    ("normal_error_p99_deg", "normal error p99 (degrees)", "log"),
    ("temporal_instability", "temporal instability (fraction)", "symlog"),
]


# Where the models suite's section of docs/results.md begins (bench/charts_models.py).
MODELS_BEGIN = "<!-- models section: begin (kept when other suites rewrite this page) -->"


def num(v):
    """JSON value as float; null (no such pixels) as NaN."""
    return float("nan") if v is None else float(v)


def save(fig, out_dir, name):
    paths = []
    for ext in ("png", "svg"):
        p = os.path.join(out_dir, name + "." + ext)
        fig.savefig(p, dpi=110, bbox_inches="tight")
        paths.append(p)
    plt.close(fig)
    return paths


def pareto(points):
    """Points (x error, y time) on the front: none other both <= and one <."""
    front = []
    for x, y in sorted(points):
        if not front or y < front[-1][1]:
            front.append((x, y))
    return front


def pareto_chart(rows, scene, out_dir, suite):
    """Per surface: one subplot per error metric, time on the vertical axis."""
    rs = [r for r in rows if r["scene"] == scene and r.get("has_reference", True)]
    configs = sorted({(r["width"], r["beams_per_pixel"]) for r in rs})
    if not rs:
        return None
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    markers = ["o", "s", "^", "D", "v", "P", "X", "*"]
    styles = ["-", "--", ":", "-."]
    for ax, (key, label, scale) in zip(axes.flat, ERROR_AXES):
        pts, groups = [], {}
        for r in rs:
            x, y = num(r["metrics"].get(key)), r["device_ms"]
            if math.isnan(x):
                continue
            ci = configs.index((r["width"], r["beams_per_pixel"]))
            ax.scatter(x, y, color=METHOD_COLOURS.get(r["method"], "grey"), marker=markers[ci % len(markers)],
                       s=42, zorder=3, edgecolors="black", linewidths=0.4)
            ax.annotate(r["setting"], (x, y), fontsize=6, xytext=(3, 3), textcoords="offset points")
            pts.append((x, y))
            groups.setdefault(ci, []).append((x, y))
        # One front per image size and beams per pixel: only those compare.
        for ci, g in groups.items():
            fx, fy = zip(*pareto(g))
            ax.step(fx, fy, where="post", color="black", linestyle=styles[ci % len(styles)], linewidth=0.8,
                    alpha=0.6, zorder=2)
        if scale == "symlog":
            ax.set_xscale("symlog", linthresh=1e-3 if key == "temporal_instability" else 1)
        elif pts and all(p[0] > 0 for p in pts):
            ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("device time (ms)")
        ax.grid(True, which="both", alpha=0.25)
    handles = [plt.Line2D([], [], color=c, marker="o", linestyle="", label=m) for m, c in METHOD_COLOURS.items()
               if any(r["method"] == m for r in rs)]
    handles += [plt.Line2D([], [], color="grey", marker=markers[i % len(markers)], linestyle="",
                           label="%d² %d bpp" % (w, b)) for i, (w, b) in enumerate(configs)]
    handles.append(plt.Line2D([], [], color="black", label="Pareto front (one per size, bpp)"))
    fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=len(handles), frameon=False)
    fig.suptitle("%s: speed against accuracy (%s suite)" % (scene, suite), y=1.06)
    fig.tight_layout()
    return save(fig, out_dir, "%s_pareto_%s" % (suite, scene))


def default_rows(rows):
    """One row per (scene, method, size, bpp): the method's default setting."""
    return [r for r in rows if r.get("default_setting")]


def fps_table(rows):
    """{scene: {method: {(width, bpp): fps}}} from the default settings."""
    t = {}
    for r in default_rows(rows):
        t.setdefault(r["scene"], {}).setdefault(r["method"], {})[(r["width"], r["beams_per_pixel"])] = (
            1000.0 / r["device_ms"] if r["device_ms"] > 0 else float("nan"))
    return t


def fps_chart(rows, out_dir, suite):
    t = fps_table(rows)
    if not t:
        return None
    scenes = sorted(t)
    methods = [m for m in METHOD_COLOURS if any(m in t[s] for s in scenes)]
    keys = sorted({k for s in scenes for m in t[s] for k in t[s][m]})
    fig, ax = plt.subplots(figsize=(max(6, 1.6 * len(scenes) * len(keys)), 4))
    width = 0.8 / max(1, len(methods))
    xs = np.arange(len(scenes) * len(keys))
    for i, m in enumerate(methods):
        vals = [t[s].get(m, {}).get(k, float("nan")) for s in scenes for k in keys]
        ax.bar(xs + (i - (len(methods) - 1) / 2) * width, vals, width, color=METHOD_COLOURS[m], label=m)
    ax.set_xticks(xs)
    ax.set_xticklabels(["%s\n%d² %d bpp" % (s, k[0], k[1]) for s in scenes for k in keys], fontsize=7)
    ax.set_yscale("log")
    ax.set_ylabel("frames per second (device time)")
    ax.legend()
    ax.grid(True, axis="y", which="both", alpha=0.25)
    ax.set_title("Frames per second, default settings (%s suite)" % suite)
    return save(fig, out_dir, "%s_fps" % suite)


def evals_chart(rows, out_dir, suite):
    rs = [r for r in default_rows(rows) if r["beams_per_pixel"] == 1]
    if not rs:
        return None
    size = max(r["width"] for r in rs)
    rs = [r for r in rs if r["width"] == size]
    labels = ["%s\n%s" % (r["scene"], r["method"]) for r in rs]
    xs = np.arange(len(rs))
    fig, ax = plt.subplots(figsize=(max(6, 0.55 * len(rs)), 4))
    iv = [r["interval_evals_per_px"] for r in rs]
    mv = [r["mean_value_evals_per_px"] for r in rs]
    pt = [r["point_evals_per_px"] for r in rs]
    ax.bar(xs, iv, color="#4c72b0", label="interval (natural)")
    ax.bar(xs, mv, bottom=iv, color="#dd8452", label="mean-value form")
    ax.bar(xs, pt, bottom=[a + b for a, b in zip(iv, mv)], color="#55a868", label="point")
    ax.set_xticks(xs)
    ax.set_xticklabels(labels, fontsize=7)
    ax.set_ylabel("evaluations per pixel")
    ax.set_title("Evaluations per pixel at %d², 1 beam per pixel, default settings" % size)
    ax.legend()
    ax.grid(True, axis="y", alpha=0.25)
    return save(fig, out_dir, "%s_evals" % suite)


def read_pfm(path):
    """A one-channel PFM (Pf): width, height, scale (< 0: little-endian)."""
    with open(path, "rb") as f:
        if f.readline().strip() != b"Pf":
            raise ValueError("%s: not a one-channel PFM" % path)
        w, h = map(int, f.readline().split())
        scale = float(f.readline())
        data = np.frombuffer(f.read(4 * w * h), dtype="<f4" if scale < 0 else ">f4")
    return np.flipud(data.reshape(h, w))  # PFM stores the bottom row first


def work_chart(row, base_dir, out_dir, suite):
    img = read_pfm(os.path.join(base_dir, row["work_map"]))
    fig, ax = plt.subplots(figsize=(5.5, 4.8))
    # Log colour scale: the work spans ~1/256 evaluation (a pixel of a
    # discarded 16-pixel tile) to hundreds on silhouettes.
    vmax = max(float(img.max()), 1.0)
    im = ax.imshow(np.maximum(img, 1e-3), cmap="inferno", norm=matplotlib.colors.LogNorm(vmin=1e-2, vmax=vmax))
    ax.set_axis_off()
    fig.colorbar(im, ax=ax, label="interval evaluations per pixel")
    ax.set_title("%s: beam caster work per pixel (%d²)" % (row["scene"], row["width"]))
    return save(fig, out_dir, "%s_work_%s" % (suite, row["scene"]))


def fmt(v, digits=3):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    if isinstance(v, float):
        if v == 0:
            return "0"
        return ("%." + str(digits) + "g") % v
    return str(v)


# Why each method fails where it does: the reasons a stress report gives, by
# the failure seen (missed, false hits, NaN, undecided, unstable).
REASONS = {
    ("sample", "missed"): "point samples step over features thinner than a step and cannot see a zero without "
                          "a sign change",
    ("ray", "missed"): "one centre ray per pixel misses features that cross a pixel but not its centre",
    ("beam", "missed"): "a beam proved empty where the reference found surface: a soundness bug",
    ("beam", "false_hits"): "interval overestimation keeps pieces near (not on) the surface: silhouettes fatten "
                            "by more than a pixel",
    ("ray", "false_hits"): "interval overestimation along the centre ray kept a segment with no root",
    ("sample", "false_hits"): "a sign change without a root (a pole or a domain edge) was taken as surface",
    ("beam", "nan_pixels"): "a non-finite value reached the output",
    ("ray", "nan_pixels"): "a non-finite value reached the output",
    ("sample", "nan_pixels"): "a non-finite value reached the output",
    ("beam", "unseen"): "the zero set has no interior (a curve or a line): the reference's point rays never meet "
                        "it, so these hits cannot be checked; they are where the curve is",
    ("ray", "blind"): "a zero without a sign change and no interior: the centre ray's leaves never touch it",
    ("sample", "blind"): "no sign change to find",
    ("beam", "undecided"): "searches ran out of budget (taken as hits, conservatively)",
    ("ray", "undecided"): "searches ran out of budget (taken as hits, conservatively)",
    ("beam", "unstable"): "coverage flickers under a 0.01° turn",
    ("ray", "unstable"): "coverage flickers under a 0.01° turn",
    ("sample", "unstable"): "coverage flickers under a 0.01° turn",
    ("analytic", "missed"): "one ray per sample: features that cross a pixel but not its rays are not seen",
    ("analytic", "false_hits"): "a root of the computed quartic that F does not have (rounding near a tangency)",
    ("analytic", "nan_pixels"): "a non-finite value reached the output",
    ("analytic", "blind"): "a zero without a sign change and no interior: only rays through it see it",
    ("analytic", "unstable"): "coverage flickers under a 0.01° turn",
}
# A method "fails" a case on: any missed or NaN pixel; false hits over 1% of
# the reference's hits (a few are expected of a conservative method near
# singular points); temporal instability over 1% of the pixels (a smooth
# silhouette flips ~0.1% under 0.01° at these sizes).
FALSE_HIT_SHARE = 0.01
# Missing over a quarter of the covered pixels is more than silhouettes:
# at 64^2 the gallery's silhouettes are ~5% of them; a sub-pixel wire, 100%.
THIN_SHARE = 0.25
INSTABILITY_LIMIT = 0.01


def failures(r):
    m = r["metrics"]
    out = []
    if not r.get("has_reference", True):
        pass  # missed and false hits are unknown without the reference
    elif (m.get("missed_full", m["missed"]) > 0 or (r["method"] == "beam" and m["missed"] > 0)
          or m["missed"] > THIN_SHARE * max(1, m["reference_hits"])):
        # A one-ray-per-pixel method misses partly covered silhouette pixels
        # by design (noted, not a failure); a fully covered one it must not,
        # nor most of what is there (a feature thinner than a pixel).
        out.append(("missed", "%d missed (%d fully covered)" % (m["missed"], m.get("missed_full", 0))))
    if r.get("has_reference", True) and m["false_hits"] > FALSE_HIT_SHARE * max(1, m["reference_hits"]):
        if m["reference_hits"] == 0:
            out.append(("unseen", "%d hits the reference cannot check" % m["false_hits"]))
        else:
            out.append(("false_hits", "%d false hits" % m["false_hits"]))
    if m["nan_pixels"] > 0:
        out.append(("nan_pixels", "%d NaN pixels" % m["nan_pixels"]))
    if r.get("undecided", 0) > 0:
        out.append(("undecided", "%d undecided" % r["undecided"]))
    ti = num(m.get("temporal_instability"))
    if not math.isnan(ti) and ti > INSTABILITY_LIMIT:
        out.append(("unstable", "%.1f%% flicker" % (100 * ti)))
    return out


def rel(path, start):
    return os.path.relpath(path, start)


def report(data, charts, md_dir, listed_in=None):
    """The Markdown page: machine, tables, charts (paths relative to md_dir).

    listed_in: a folder whose charts are named, not shown (charts whose path
    lies inside md_dir are shown either way)."""
    rows = data["results"]
    suite = data["suite"]
    L = ["# beamcast bench: %s suite" % suite, ""]
    L.append("Machine: **%s** (%s), %s; commit `%s`%s, %s. Median device time of %s frames after one warm-up "
             "frame; errors against the CPU reference (8x8 rays per pixel), docs/spec.md §4." %
             (data.get("device", "?"), data.get("driver", "?"), data.get("cpu", "?"), data.get("commit", "?"),
              " (working tree modified)" if data.get("tree_dirty") else "", data.get("date", "?"),
              data.get("frames", "?")))
    L.append("")
    L.append("Regenerate: `%s`%s." % (data.get("command", "build/beamcast bench --suite " + suite),
                                       " (`make results` runs the quick suite so)" if listed_in else ""))
    L.append("The charts this page shows are drawn into docs/charts/ by the same command; they are not tracked, "
             "so a fresh clone shows them once it has been run.")
    L.append("")
    # Headline: default settings per method.
    t = fps_table(rows)
    if t:
        keys = sorted({k for s in t for m in t[s] for k in t[s][m]})
        L.append("## Frames per second (default settings; device time)")
        L.append("")
        L.append("| surface | method | " + " | ".join("%d² %d bpp" % k for k in keys) + " |")
        L.append("|---|---|" + "---:|" * len(keys))
        for s in sorted(t):
            for m in METHOD_COLOURS:
                if m in t[s]:
                    L.append("| %s | %s | " % (s, m) + " | ".join(fmt(t[s][m].get(k), 3) for k in keys) + " |")
        L.append("")
    # Issue 21's tightness measure: the default beam method against an exactly conservative one.
    cons = {}
    for r in rows:
        if r["method"] == "beam" and r.get("default_setting", True) and r.get("has_reference", True):
            cons.setdefault(r["scene"], {})[(r["width"], r["beams_per_pixel"])] = num(
                r["metrics"].get("coverage_error_ratio"))
    if cons:
        keys = sorted({k for s in cons for k in cons[s]})
        L.append("## Coverage error over an exactly conservative method's (beam, default settings)")
        L.append("")
        L.append("The beam method's coverage error divided by the one a method that covers exactly the pixels "
                 "(or, with 4 beams per pixel, the quarters) any of the reference's rays hit would score "
                 "(docs/spec.md §4): 1 is as tight as an exactly conservative method.")
        L.append("")
        L.append("| surface | " + " | ".join("%d² %d bpp" % k for k in keys) + " |")
        L.append("|---|" + "---:|" * len(keys))
        for sname in sorted(cons):
            L.append("| %s | " % sname + " | ".join(fmt(cons[sname].get(k), 3) for k in keys) + " |")
        L.append("")
    L.append("## Every configuration")
    L.append("")
    L.append("| surface | size | bpp | method | setting | device ms | iv/px | mvf/px | pt/px | missed | false hits "
             "| coverage err | ÷ conservative | depth p50 | depth p99 | normal p99 ° | NaN | unstable |")
    L.append("|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        m = r["metrics"]
        ref = r.get("has_reference", True)
        L.append("| %s | %d² | %d | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %d | %s |" % (
            r["scene"], r["width"], r["beams_per_pixel"], r["method"], r["setting"], fmt(r["device_ms"]),
            fmt(r["interval_evals_per_px"]), fmt(r["mean_value_evals_per_px"]), fmt(r["point_evals_per_px"]),
            m["missed"] if ref else "no ref", m["false_hits"] if ref else "no ref", fmt(num(m["coverage_error"])),
            fmt(num(m.get("coverage_error_ratio")), 3), fmt(num(m["depth_error_median"])),
            fmt(num(m["depth_error_p99"])), fmt(num(m["normal_error_p99_deg"])), m["nan_pixels"],
            fmt(num(m.get("temporal_instability")))))
    L.append("")
    # Pareto winners: per surface and metric, the fastest point with the least error.
    L.append("## Pareto winners")
    L.append("")
    L.append("Per surface and error metric, the configurations on the front (no other is both faster and more "
             "accurate), fastest first.")
    L.append("")
    for s in sorted({r["scene"] for r in rows}):
        rs = [r for r in rows if r["scene"] == s]
        for key, label, _ in ERROR_AXES:
            pts = [(num(r["metrics"].get(key)), r["device_ms"], r) for r in rs]
            pts = [p for p in pts if not math.isnan(p[0])]
            front, best = [], None
            for x, y, r in sorted(pts, key=lambda p: (p[0], p[1])):
                if best is None or y < best:
                    front.append(r)
                    best = y
            if front:
                L.append("- %s, %s: %s" % (s, label, "; ".join(
                    "%s %s %d² %dbpp (%s ms, %s)" % (r["method"], r["setting"], r["width"], r["beams_per_pixel"],
                                                     fmt(r["device_ms"]), fmt(num(r["metrics"].get(key))))
                    for r in reversed(front))))
    L.append("")
    if suite == "stress":
        L.append("## Where each method fails")
        L.append("")
        desc = data.get("scenes", {})
        failed_by = {}
        for s in sorted({r["scene"] for r in rows}):
            L.append("### %s" % s)
            if not all(r.get("has_reference", True) for r in rows if r["scene"] == s):
                L.append("")
                L.append("No CPU reference within the time limit (interval arithmetic fails in double too): "
                         "missed and false hits are unknown; NaN pixels, undecided searches, stability and time "
                         "are measured.")
            if s in desc and desc[s].get("description"):
                L.append("")
                L.append("> " + desc[s]["description"].replace("\n", "\n> "))
            L.append("")
            scene_rows = [r for r in rows if r["scene"] == s and r.get("default_setting")]
            # A zero set the reference's rays cannot meet (a curve): where a
            # conservative method found it, a method that draws nothing missed it.
            unseen = any(f[0] == "unseen" for r in scene_rows for f in failures(r))
            for r in scene_rows:
                fs = [f for f in failures(r) if f[0] != "unseen"]
                if fs or (unseen and r["metrics"]["method_hits"] == 0):
                    failed_by.setdefault(r["method"], set()).add(s)
                if unseen and r["metrics"]["method_hits"] == 0:
                    fs.append(("blind", "draws nothing where the beam caster found the zero set"))
                notes = [f for f in failures(r) if f[0] == "unseen"]
                at = "%d² %d bpp" % (r["width"], r["beams_per_pixel"])
                m = r["metrics"]
                sil = ""
                if r.get("has_reference", True) and m["missed"] > m.get("missed_full", 0):
                    sil = "; misses %d partly covered silhouette pixels" % (m["missed"] - m.get("missed_full", 0))
                sil += "".join("; %s: %s" % (what, REASONS.get((r["method"], kind), "")) for kind, what in notes)
                if not fs:
                    L.append("- **%s** passes at %s (%s ms%s)." % (r["method"], at, fmt(r["device_ms"]), sil))
                else:
                    L.append("- **%s fails** at %s: %s." % (r["method"], at, "; ".join(
                        "%s: %s" % (what, REASONS.get((r["method"], kind), "")) for kind, what in fs)))
            L.append("")
        L.append("## Failures by method")
        L.append("")
        for meth in METHOD_COLOURS:
            failed = sorted(failed_by.get(meth, set()))
            if any(r["method"] == meth for r in rows):
                L.append("- **%s** fails: %s" % (meth, ", ".join(failed) if failed else "none"))
        L.append("")
    shown = [(t, p) for t, p in charts if listed_in is None or not rel(p, md_dir).startswith("..")]
    named = [(t, p) for t, p in charts if (t, p) not in shown]
    if charts:
        L.append("## Charts")
        L.append("")
        for title, path in shown:
            L.append("### %s" % title)
            L.append("")
            L.append("![%s](%s)" % (title, rel(path, md_dir)))
            L.append("")
    if named:
        L.append("The other charts (PNG and SVG), drawn into `%s` by the command above (not tracked):" % listed_in)
        L.append("")
        for title, path in named:
            L.append("- %s: `%s`" % (title, os.path.basename(path)))
        L.append("")
    return "\n".join(L) + "\n"


def docs_copies(charts, suite, md_dir):
    """Copies the DOCS_CHARTS of `charts` as PNG into md_dir/charts; returns
    `charts` with those entries pointing at the copies."""
    keep = {"%s_%s" % (suite, name) for name in DOCS_CHARTS}
    out = []
    for title, path in charts:
        stem = os.path.splitext(os.path.basename(path))[0]
        if stem in keep:
            dst = os.path.join(md_dir, "charts", stem + ".png")
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            shutil.copyfile(path, dst)
            path = dst
        out.append((title, path))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results")
    ap.add_argument("--out")
    ap.add_argument("--results-md")
    a = ap.parse_args()
    with open(a.results) as f:
        data = json.load(f)
    base = os.path.dirname(os.path.abspath(a.results))
    out = a.out or base
    os.makedirs(out, exist_ok=True)
    rows, suite = data["results"], data["suite"]
    if suite == "models":
        import charts_models  # noqa: E402 (bench/charts_models.py, beside this file)
        return charts_models.models_main(data, out, a.results_md)
    charts = []
    for s in sorted({r["scene"] for r in rows}):
        p = pareto_chart(rows, s, out, suite)
        if p:
            charts.append(("%s: time against error" % s, p[0]))
    for title, fn in (("Frames per second", fps_chart), ("Evaluations per pixel", evals_chart)):
        p = fn(rows, out, suite)
        if p:
            charts.append((title, p[0]))
    for r in rows:
        if r.get("work_map"):
            p = work_chart(r, base, out, suite)
            charts.append(("%s: beam caster work per pixel" % r["scene"], p[0]))
    md = os.path.join(out, "%s_report.md" % suite)
    with open(md, "w") as f:
        f.write(report(data, charts, out))
    print("wrote %s and %d charts (PNG + SVG) in %s" % (md, len(charts), out))
    if a.results_md:
        d = os.path.dirname(os.path.abspath(a.results_md))
        os.makedirs(d, exist_ok=True)
        listed_in = os.path.relpath(out)
        listed_in = (os.path.abspath(out) if listed_in.startswith("..") else listed_in).replace(os.sep, "/") + "/"
        page = report(data, docs_copies(charts, suite, d), d, listed_in)
        old = open(a.results_md).read() if os.path.exists(a.results_md) else ""
        if MODELS_BEGIN in old:  # the models section (bench/charts_models.py) and the hand-written ones after it stay
            page = page.rstrip("\n") + "\n\n" + old[old.index(MODELS_BEGIN):]
        with open(a.results_md, "w") as f:
            f.write(page)
        print("wrote %s and its charts in %s" % (a.results_md, os.path.join(d, "charts")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
