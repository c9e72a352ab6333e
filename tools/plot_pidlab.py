#!/usr/bin/python3
"""Plot skein-pidlab's CSV as the paper's Fig. 8 (output vs time) and Fig. 9 (error vs time).

Usage: /usr/bin/python3 tools/plot_pidlab.py CSV OUTDIR
Writes OUTDIR/fig8_pid_output.png and OUTDIR/fig9_pid_error.png.
The CSV is `skein-pidlab --csv FILE`: t_ms, setpoint, then <strategy>_output, <strategy>_error,
<strategy>_u per strategy.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        if not header or header[:2] != ["t_ms", "setpoint"]:
            raise ValueError(f"{path}: not a skein-pidlab CSV (header must start t_ms,setpoint)")
        cols = {name: [] for name in header}
        for lineno, row in enumerate(reader, start=2):
            if len(row) != len(header):
                raise ValueError(f"{path}:{lineno}: {len(row)} fields, header has {len(header)}")
            for name, value in zip(header, row):
                cols[name].append(float(value))
    strategies = [h[: -len("_output")] for h in header if h.endswith("_output")]
    if not strategies or not cols["t_ms"]:
        raise ValueError(f"{path}: no strategy columns or no rows")
    return cols, strategies


# Distinct line styles: several strategies nearly coincide (conditional ~ multi_type).
STYLE = {"none": "-", "clamp": "-.", "conditional": ":", "back_calculation": (0, (5, 2)),
         "multi_type": "-"}


def style(s):
    return dict(linestyle=STYLE.get(s, "-"), linewidth=2.4 if s in ("multi_type", "none") else 1.6,
                zorder=3 if s == "conditional" else 2)


def main(argv):
    if len(argv) != 3:
        print("usage: plot_pidlab.py CSV OUTDIR", file=sys.stderr)
        return 2
    try:
        cols, strategies = load(argv[1])
    except (OSError, ValueError) as e:
        print(f"plot_pidlab: {e}", file=sys.stderr)
        return 2
    os.makedirs(argv[2], exist_ok=True)
    t = cols["t_ms"]

    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(t, cols["setpoint"], "k--", linewidth=1.2, label="set-point")
    for s in strategies:
        ax.plot(t, cols[s + "_output"], label=s, **style(s))
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("output")
    ax.set_title("Fig. 8: PID output, set-point 1000 then a larger set-point as disturbance")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    out8 = os.path.join(argv[2], "fig8_pid_output.png")
    fig.savefig(out8, dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.axhline(0.0, color="k", linestyle="--", linewidth=1.2, label="expected error 0")
    for s in strategies:
        ax.plot(t, cols[s + "_error"], label=s, **style(s))
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("error (set-point - output)")
    ax.set_title("Fig. 9: PID error")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    fig.tight_layout()
    out9 = os.path.join(argv[2], "fig9_pid_error.png")
    fig.savefig(out9, dpi=120)
    plt.close(fig)
    print(out8)
    print(out9)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
