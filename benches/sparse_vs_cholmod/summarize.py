"""Medians and ratios of benches/sparse_vs_cholmod.sh results (JSON lines
with 'case' and 'tool' added); prints a Markdown table."""
import json
import statistics
import sys
from collections import defaultdict

rows = defaultdict(list)
for line in open(sys.argv[1]):
    line = line.strip()
    if line:
        r = json.loads(line)
        rows[(r["case"], r["tool"])].append(r)

def med(rs, k):
    return statistics.median(r[k] for r in rs)

cases = sorted({c for c, _ in rows}, key=lambda c: (float(c.split("-")[1]), c))
tools = ["isopile auto", "isopile amd", "isopile nd", "cholmod", "scipy"]
print("| matrix | n | tool | ordering | nnz(L) | analyse s | factor s | analyse+factor s | ratio to CHOLMOD | paired ratios | solve s | residual | runs |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for c in cases:
    ch = rows.get((c, "cholmod"))
    ref = med(ch, "analyze_s") + med(ch, "factor_s") if ch else None
    for t in tools:
        rs = rows.get((c, t))
        if not rs:
            continue
        a, f = med(rs, "analyze_s"), med(rs, "factor_s")
        ratio = f"{(a + f) / ref:.2f}" if ref else "n/a"
        # repetition k of the tool against repetition k of CHOLMOD, which
        # ran right after it: the machine's load is shared by the pair
        paired = "n/a"
        if ch and t != "cholmod":
            pr = sorted((r["analyze_s"] + r["factor_s"]) / (q["analyze_s"] + q["factor_s"])
                        for r, q in zip(rs, ch))
            paired = ", ".join(f"{x:.2f}" for x in pr)
        print(f"| {c} | {rs[0]['n']} | {t} | {rs[0]['ordering']} | {rs[0]['nnz_l']:.3g} | {a:.3f} | {f:.3f} | {a + f:.3f} | {ratio} | {paired} | {med(rs, 'solve_s'):.3f} | {max(r['relative_residual'] for r in rs):.1e} | {len(rs)} |")
