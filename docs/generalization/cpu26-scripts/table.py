"""Per-object success of several reports side by side (markdown)."""
import gzip, json, sys
cols = [a.split("=", 1) for a in sys.argv[1:]]
reps = [(n, json.load(gzip.open(p))) for n, p in cols]
objs = list(reps[0][1]["objects"])
print("| object | " + " | ".join(n for n, _ in reps) + " |")
print("|---|" + "---|" * len(reps))
for o in objs:
    print(f"| {o} | " + " | ".join(f"{r['objects'][o]['success_rate']:.3f}" if o in r["objects"] else "-" for _, r in reps) + " |")
means = []
for _, r in reps:
    v = [r["objects"][o]["success_rate"] for o in objs]
    means.append(f"{sum(v)/len(v):.4f} / {min(v):.3f}")
print("| mean / lowest | " + " | ".join(means) + " |")
