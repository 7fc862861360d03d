"""The paper's path under |tau_i| <= 1 N m and |q_dot_i| <= 0.5 rad/s: the minimum-duration quintic, the
time-optimal law (TOPP-RA) and its smoothed variant; durations, active bounds and a figure of torques and
joint rates against the bounds.

    python examples/limits_example.py [OUT_DIR]     # writes OUT_DIR/limits_example.png (default ffplan-out)
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ffplan  # noqa: E402


def run(out_dir="ffplan-out"):
    p = ffplan.SystemParams.paper_example()
    start, goal = np.radians([10, 40, 45]), np.radians([-45, 60, 70])
    plan = ffplan.plan(p, start, goal, T=10.0, b4=1.0)
    limits = ffplan.Limits(tau_max=(1.0, 1.0), q_dot_max=(0.5, 0.5))
    laws = {m: ffplan.retime(plan, limits, method=m) for m in ("quintic", "time_optimal", "smooth")}
    lines = [f"paper's path, |tau_i| <= 1 N m, |q_dot_i| <= 0.5 rad/s (the quintic of T = 10 s needs "
             f"{np.abs(plan.sample(np.linspace(0, 10, 4001)).tau).max():.3f} N m)"]
    for m, r in laws.items():
        lines.append(f"  {m:13s} T = {r.T:8.4f} s   limited by {r.limiting}")
    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    colors = {"quintic": "tab:gray", "time_optimal": "tab:red", "smooth": "tab:blue"}
    for m, r in laws.items():
        t = np.linspace(0, r.T, 4001)
        tr = r.sample(t)
        for j in range(2):
            axes[0, j].plot(t, tr.tau[:, j], color=colors[m], lw=1.4, label=f"{m} (T = {r.T:.2f} s)")
            axes[1, j].plot(t, tr.q_dot[:, j], color=colors[m], lw=1.4)
    for j in range(2):
        for row, bound, unit in ((0, limits.tau_max[j], "N m"), (1, limits.q_dot_max[j], "rad/s")):
            ax = axes[row, j]
            ax.axhline(bound, color="k", ls="--", lw=0.8)
            ax.axhline(-bound, color="k", ls="--", lw=0.8)
            ax.grid(alpha=0.3)
        axes[0, j].set_title(f"joint {j + 1}")
        axes[0, j].set_ylabel(f"tau_{j + 1} (N m)")
        axes[1, j].set_ylabel(f"q{j + 1}_dot (rad/s)")
        axes[1, j].set_xlabel("t (s)")
    axes[0, 0].legend(loc="lower right", fontsize=8)
    fig.suptitle("Same path, three time laws under |tau| <= 1 N m, |q_dot| <= 0.5 rad/s (dashed)")
    fig.tight_layout()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    png = out / "limits_example.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return laws, lines, png


if __name__ == "__main__":
    _, text, path = run(sys.argv[1] if len(sys.argv) > 1 else "ffplan-out")
    print("\n".join(text))
    print(f"figure: {path}")
