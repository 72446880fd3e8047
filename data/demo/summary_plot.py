# data/demo/summary_plot.py: the demo report's Fig. 7 style summary (prescient demo runs it with argv[1] = report.json as
# written so far, argv[2] = the PNG): per dataset, the right hand's errors live, offline on the robot and offline.
import json, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
d = json.load(open(sys.argv[1]))
ds = d["datasets"]
fig, axes = plt.subplots(1, len(ds), figsize=(5.6 * len(ds), 4.6), squeeze=False)
for ax, x in zip(axes[0], ds):
    labels = ["all", "after transition"]
    f = lambda v: float("nan") if v is None else v
    pair = lambda key: [f(x.get(key + "_all_cm")), f(x.get(key + "_after_cm"))]
    # like for like: the live robot's measured states beside the offline replay on the robot, then the offline
    # replay on the references (what the robot was asked)
    bars = [("delayed", "#7f7f7f", "not compensated (live, measured)"),
            ("compensated", "#1f77b4", "compensated (live, measured)"),
            ("offline_robot_delayed", "#a9a9a9", "not compensated (offline, on the robot)"),
            ("offline_robot_compensated", "#6baed6", "compensated (offline, on the robot)"),
            ("offline_delayed", "#d9d9d9", "not compensated (offline, references)"),
            ("offline_compensated", "#c6dbef", "compensated (offline, references)")]
    pos = np.arange(2)
    w = 0.13
    for k, (key, color, label) in enumerate(bars):
        ax.bar(pos + (k - 2.5) * w, pair(key), w, color=color, label=label)
    ax.axhline(f(x.get("ideal_cm")), color="k", ls="--", lw=1, label="robot tracking, no delay")
    ax.set_xticks(pos); ax.set_xticklabels(labels)
    ax.set_ylabel("right-hand error, operator vs seen [cm]")
    ax.set_title("%s\n%d motions, %.2f s round trip" % (x["title"], x["motions"], d["round_trip_s"]), fontsize=10)
    ax.grid(alpha=0.3, axis="y")
handles, names = axes[0][0].get_legend_handles_labels()  # the line first, then the six bars
order = [1, 3, 5, 0, 2, 4, 6]  # two columns: not compensated (and the tracking line), compensated
fig.legend([handles[i] for i in order], [names[i] for i in order], loc="lower center", ncol=2, fontsize=7,
           frameon=False)
fig.tight_layout(rect=(0, 0.16, 1, 1)); fig.savefig(sys.argv[2], dpi=110)
