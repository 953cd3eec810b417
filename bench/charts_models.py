"""The models suite's chart and report (`beamcast bench --suite models`,
app/bench_models.cpp), for bench/charts.py, which calls models_main.

    models_time     per model: time per frame against image size, beamcast
                    (device and wall time) beside fidget and libfive
    models_report.md  the table, the peers, what each number includes

With --results-md, only the models section of that page is replaced (between
the markers below; appended if the page has none); bench/charts.py keeps the
section when another suite rewrites the page, so one page holds both.
"""
import os
import shutil

import numpy as np

from charts import fmt, plt, rel, save

# The models section of docs/results.md: the outer markers enclose what the
# other suites keep (notes written by hand included), the inner ones what the
# models suite regenerates.
MODELS_BEGIN = "<!-- models section: begin (kept when other suites rewrite this page) -->"
MODELS_END = "<!-- models section: end -->"
MODELS_TABLE_BEGIN = "<!-- models table: begin (written by bench/charts.py from models.json) -->"
MODELS_TABLE_END = "<!-- models table: end -->"
TOOL_STYLES = {  # (label, colour, line style) per (tool, time)
    ("beamcast", "frame_ms"): ("beamcast (device time)", "#d95f02", "-"),
    ("beamcast", "wall_ms"): ("beamcast (wall time per frame)", "#d95f02", ":"),
    ("fidget", "frame_ms"): ("fidget JIT (ms/frame)", "#1b9e77", "-"),
    ("libfive", "frame_ms"): ("libfive (Heightmap::render)", "#7570b3", "-"),
}


def whole(v):
    """A figure in whole units (milliseconds, megabytes), or a dash."""
    return "–" if v is None else "%.0f" % v


def ms(v):
    """A time: whole milliseconds from 100 up, else three digits; or a dash."""
    return "–" if v is None else ("%.0f" % v if v >= 100 else "%.3g" % v)


def models_time_chart(data, out_dir):
    """Per model: time per frame against image side, every tool, log-log;
    each round's value a dot, the medians joined."""
    rows = [r for r in data["results"] if r["status"] == "ok"]
    scenes = sorted({r["scene"] for r in data["results"]})
    if not scenes:
        return None
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.6 * len(scenes), 4), squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        for (tool, key), (label, colour, style) in TOOL_STYLES.items():
            rs = [r for r in rows if r["scene"] == scene and r["tool"] == tool and r.get(key) is not None]
            if not rs:
                continue
            sizes = sorted({r["size"] for r in rs})
            meds = [float(np.median([r[key] for r in rs if r["size"] == s])) for s in sizes]
            ax.plot(sizes, meds, color=colour, linestyle=style, marker="o", label=label)
            ax.scatter([r["size"] for r in rs], [r[key] for r in rs], color=colour, s=8, alpha=0.4)
        skipped = [r for r in data["results"] if r["scene"] == scene and r["status"] != "ok"
                   and r["tool"] == "beamcast"]
        if skipped:
            ax.text(0.02, 0.02, "beamcast: %s (%s)" % (skipped[0]["status"], skipped[0]["note"][:60]),
                    transform=ax.transAxes, fontsize=7)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xticks(data.get("sizes", []))
        ax.set_xticklabels(["%d²" % s for s in data.get("sizes", [])])
        ax.set_xlabel("image size")
        ax.set_ylabel("ms per frame")
        ax.set_title(scene)
        ax.grid(True, which="both", alpha=0.25)
    handles, labels = [], []
    for ax in axes[0]:
        for h, l in zip(*ax.get_legend_handles_labels()):
            if l not in labels:
                handles.append(h)
                labels.append(l)
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=len(labels), frameon=False)
    fig.suptitle("Time per frame against image size, %d threads, median of %d rounds" %
                 (data.get("threads", 0), data.get("rounds", 0)), y=1.17)
    fig.tight_layout()
    return save(fig, out_dir, "models_time")


def models_table(data, chart, md_dir):
    """The models suite's part of the page: machine, table, how measured."""
    L = [MODELS_TABLE_BEGIN, ""]
    L.append("Machine: **%s** (%s), %s; load average %s at the start; commit `%s`%s, %s. %d threads for every "
             "renderer, %d rounds of each (model, size) by each renderer in turn (the order reversed every other "
             "round), %d frames a process; medians over the rounds." %
             (data.get("device", "?"), data.get("driver", "?"), data.get("cpu", "?"), data.get("load_average", "?"),
              data.get("commit", "?"), " (working tree modified)" if data.get("tree_dirty") else "",
              data.get("date", "?"), data.get("threads", 0), data.get("rounds", 0), data.get("frames", 0)))
    L.append("")
    L.append("Regenerate: `%s`." % data.get("command", "build/beamcast bench --suite models"))
    L.append("")
    peers = data.get("peers", {})
    for name in ("fidget", "libfive"):
        p = peers.get(name, {})
        L.append("- %s: %s" % (name, ("absent: " + p["absent"]) if p.get("absent") else
                                "`%s` at %s, run as `%s`" % (p.get("exe", "?"), p.get("commit", "?"),
                                                             p.get("command", "?"))))
    L.append("- pool: %s" % data.get("pool", "?"))
    L.append("")
    L.append("| model | nodes | size | beamcast device ms | beamcast wall ms | fidget ms | libfive ms | fidget / "
             "beamcast (device; ratio of the medians) | fidget / beamcast (wall) | beamcast compile ms | beamcast peak MB | fidget peak MB "
             "| iv/px | mvf/px | pt/px | ops per eval, per grid | pool used |")
    L.append("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|")
    rows = data["results"]
    for s in data.get("summary", []):
        b = [r for r in rows if r["scene"] == s["scene"] and r["size"] == s["size"] and r["tool"] == "beamcast"
             and r["status"] == "ok"]

        def med(key):
            v = [r[key] for r in b if r.get(key) is not None]
            return float(np.median(v)) if v else None
        ops = b[0]["ops_per_eval_by_level"] if b else []
        L.append("| %s | %d | %d² | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            s["scene"], s["nodes"], s["size"],
            ms(s["beamcast_frame_ms"]) if s["beamcast_frame_ms"] is not None else (s["skipped"] and "skipped" or "–"),
            ms(s["beamcast_wall_ms"]), ms(s["fidget_ms"]), ms(s["libfive_ms"]),
            fmt(s["fidget_over_beamcast"]), fmt(s["fidget_over_beamcast_wall"]), whole(s["beamcast_compile_ms"]),
            whole(s["beamcast_peak_rss_mb"]), whole(s["fidget_peak_rss_mb"]), fmt(med("interval_evals_per_px")),
            fmt(med("mean_value_evals_per_px")), fmt(med("point_evals_per_px")),
            " / ".join("%g" % o for o in ops) if ops else "–", fmt(med("pool_used"))))
    L.append("")
    bad = [r for r in rows if r["status"] not in ("ok", "absent")]
    if bad:
        L.append("Not measured:")
        L.append("")
        for r in bad:
            L.append("- %s %s at %d², round %d: %s (%s)" % (r["tool"], r["scene"], r["size"], r["round"],
                                                            r["status"], r["note"]))
        L.append("")
    L.append("What each number includes:")
    L.append("")
    for k, v in data.get("measures", {}).items():
        L.append("- `%s`: %s." % (k, v))
    L.append("- `ops per eval, per grid`: the mean number of ops an interval evaluation runs at each grid of the "
             "beam caster (after pruning, once there is any; today the whole model at every grid).")
    L.append("")
    if chart:
        L.append("![time against image size](%s)" % rel(chart, md_dir))
        L.append("")
    L.append(MODELS_TABLE_END)
    return "\n".join(L) + "\n"


def splice_models(page, table):
    """`page` with its models table replaced by `table` (the section is
    appended if the page has none; kept whole if table is None)."""
    if MODELS_BEGIN in page and MODELS_END in page:
        a, rest = page.split(MODELS_BEGIN, 1)
        section, b = rest.split(MODELS_END, 1)
        section = MODELS_BEGIN + section + MODELS_END
    else:
        a, b = page, ""
        section = "\n".join([MODELS_BEGIN, "", "## Models (`beamcast bench --suite models`)", "",
                             MODELS_TABLE_BEGIN, MODELS_TABLE_END, "", MODELS_END, ""])
    if table is not None:
        if MODELS_TABLE_BEGIN in section and MODELS_TABLE_END in section:
            head, tail_ = section.split(MODELS_TABLE_BEGIN, 1)
            section = head + table.rstrip("\n") + tail_.split(MODELS_TABLE_END, 1)[1]
        else:
            section = section.replace(MODELS_END, table + MODELS_END)
    return a.rstrip("\n") + "\n\n" + section + b


def models_main(data, out, results_md):
    p = models_time_chart(data, out)
    chart = p[0] if p else None
    md = os.path.join(out, "models_report.md")
    with open(md, "w") as f:
        f.write("# beamcast bench: models suite\n\n" + models_table(data, chart, out))
    print("wrote %s and %d chart (PNG + SVG) in %s" % (md, 1 if chart else 0, out))
    if results_md:
        d = os.path.dirname(os.path.abspath(results_md))
        if chart:
            dst = os.path.join(d, "charts", "models_time.png")
            os.makedirs(os.path.dirname(dst), exist_ok=True)
            shutil.copyfile(chart, dst)
            chart = dst
        page = open(results_md).read() if os.path.exists(results_md) else ""
        with open(results_md, "w") as f:
            f.write(splice_models(page, models_table(data, chart, d)))
        print("wrote the models section of %s" % results_md)
    return 0
