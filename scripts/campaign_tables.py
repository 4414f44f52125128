"""Shared tabulation of the scenario campaigns (scripts/box_filling_campaign.py, scripts/ssm_campaign.py): per-seed
tables, totals as mean ± sd (min–max), the paired difference of two variants on the same seeds with its 95 % t
interval, and the campaign.md / campaign.json files.

A column is (key, header, format); a run is a dict with "seed", "crashed" and the column keys (None or NaN: no
value). Imported by the two campaign scripts (same directory).
"""
import json
import math

# t quantile (two-sided 95 %) for n − 1 degrees of freedom; the normal's 1.96 at 30 and beyond
_TQ = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26, 10: 2.23, 15: 2.13, 20: 2.09,
       25: 2.06, 30: 2.04}


def _missing(x):
    return x is None or (isinstance(x, float) and math.isnan(x))


def stats(v):
    """n, mean, sample sd, min, max of the values present; None when there is none."""
    v = [x for x in v if not _missing(x)]
    if not v:
        return None
    n = len(v)
    mean = sum(v) / n
    sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1)) if n > 1 else 0.0
    return {"n": n, "mean": mean, "sd": sd, "min": min(v), "max": max(v)}


def fmt(f, x):
    return "—" if _missing(x) else f.format(x)


def t_quantile(dof):
    return _TQ.get(dof) or (_TQ[max(x for x in _TQ if x <= dof)] if 0 < dof < 30 else 1.96)


def summarize(per_run, variants, cols):
    """Per variant and column: stats over the runs that did not crash, and the crash count."""
    summary = {m: {k: stats([r.get(k) for r in per_run[m] if not r["crashed"]]) for k, _, _ in cols} for m in variants}
    for m in variants:
        summary[m]["crashed"] = sum(r["crashed"] for r in per_run[m])
    return summary


def per_seed_table(title, runs, cols, extra=None):
    """A markdown table, one row per seed; `extra` = (header, run → text, text for a crashed run) adds a column."""
    lines = [title, "",
             "| seed | " + " | ".join(h for _, h, _ in cols) + (f" | {extra[0]}" if extra else "") + " |",
             "| --- | " + " | ".join("---" for _ in cols) + (" | ---" if extra else "") + " |"]
    for r in runs:
        if r["crashed"]:
            lines.append(f"| {r['seed']} | " + " | ".join("—" for _ in cols) + (f" | {extra[2]}" if extra else "") +
                         " |")
        else:
            lines.append(f"| {r['seed']} | " + " | ".join(fmt(f, r.get(k)) for k, _, f in cols) +
                         (f" | {extra[1](r)}" if extra else "") + " |")
    lines.append("")
    return lines


def totals_table(variants, summary, cols, runs, extra_rows=()):
    """Mean ± sd (min–max) per column and variant (means of counts with one decimal); `extra_rows` are (header,
    [text per variant]) rows appended before the crash count."""
    lines = ["### Totals: mean ± sd (min–max) over the seeds", "",
             "| metric | " + " | ".join(variants) + " |", "| --- | " + " | ".join("---" for _ in variants) + " |"]
    for k, h, f in cols:
        f = f.replace(".0f", ".1f")
        cells = []
        for m in variants:
            s = summary[m][k]
            cells.append("—" if s is None else f"{f.format(s['mean'])} ± {f.format(s['sd'])} ({f.format(s['min'])}–"
                         f"{f.format(s['max'])})" + ("" if s["n"] == runs else f", n = {s['n']}"))
        lines.append(f"| {h} | " + " | ".join(cells) + " |")
    for h, cells in extra_rows:
        lines.append(f"| {h} | " + " | ".join(cells) + " |")
    lines.append("| crashed runs | " + " | ".join(str(summary[m]["crashed"]) for m in variants) + " |")
    lines.append("")
    return lines


def paired_table(a, b, per_run, cols):
    """The difference a − b over the seeds both ran: mean ± sd, the 95 % t interval of the mean, and the signs.
    Returns (lines, {key: stats with ci95})."""
    paired = {}
    lines = [f"### Paired difference {a} − {b} (same seed)", "",
             "| metric | mean ± sd | 95 % interval of the mean | seeds a > b / a < b / equal |", "| --- | --- | --- | --- |"]
    for k, h, f in cols:
        d = [ra[k] - rb[k] for ra, rb in zip(per_run[a], per_run[b])
             if not ra["crashed"] and not rb["crashed"] and not _missing(ra.get(k)) and not _missing(rb.get(k))]
        s = stats(d)
        if s is None:
            continue
        f = f.replace(".0f", ".1f")
        half = t_quantile(s["n"] - 1) * s["sd"] / math.sqrt(s["n"]) if s["n"] > 1 else float("nan")
        paired[k] = dict(s, ci95=[s["mean"] - half, s["mean"] + half])
        gt, lt = sum(x > 0 for x in d), sum(x < 0 for x in d)
        lines.append(f"| {h} | {f.format(s['mean'])} ± {f.format(s['sd'])} | "
                     f"[{f.format(s['mean'] - half)}, {f.format(s['mean'] + half)}] | {gt} / {lt} / {len(d) - gt - lt} |")
    lines.append("")
    return lines, paired


def write(out, meta, lines):
    """OUT/campaign.json (meta) and OUT/campaign.md (the lines), and the tables on stdout."""
    json.dump(meta, open(f"{out}/campaign.json", "w"), indent=1)
    open(f"{out}/campaign.md", "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
