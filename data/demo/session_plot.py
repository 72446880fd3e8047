# data/demo/session_plot.py: the demo report's Fig. 6 style plot of one motion (prescient demo runs it with argv[1] = a
# JSON file {compensated, delayed: operator_log.csv paths; motion; transition_end_s (optional); title}, argv[2] = the PNG).
import csv, json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
d = json.load(open(sys.argv[1]))
def load(path):
    rows = list(csv.DictReader(open(path)))
    return rows
comp, dela = load(d["compensated"]), load(d["delayed"])
k = d["motion"]
axes_names = ["x", "y", "z"]
fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
for i, a in enumerate(axes_names):
    ax = axes[i]
    for rows, label, color, key in [(comp, "operator (now)", "k", "op_"), (comp, "seen, compensated", "#1f77b4", "seen_"),
                                    (dela, "seen, not compensated", "#7f7f7f", "seen_")]:
        t = [float(r["motion_t_s"]) for r in rows if r["motion"] == str(k) or r["motion"] == "%d.0" % k or (r["motion"].split(".")[0] == str(k))]
        y = [100 * float(r[key + "right_hand_" + a]) for r in rows if r["motion"].split(".")[0] == str(k)]
        ax.plot(t[:len(y)], y, color=color, lw=1.6 if key == "op_" else 1.3, label=label)
    te = d.get("transition_end_s")
    if te is not None: ax.axvline(te, color="#2ca02c", ls=":", lw=1)
    ax.set_ylabel("right hand %s [cm]" % a); ax.grid(alpha=0.3)
axes[0].legend(fontsize=8, loc="best")
axes[0].set_title(d["title"])
axes[-1].set_xlabel("motion time at the operator [s]")
fig.tight_layout(); fig.savefig(sys.argv[2], dpi=110)
