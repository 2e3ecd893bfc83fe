"""Draw docs/img/standard-test.png, the picture at the top of the README and of the site.

    python docs/img/standard_test_figure.py

The thesis's standard test (Section 5.1.3, Figure 5.2) with the default set
``thesis-calibrated``: the motor speed after the 40 -> 100 rad/s step at 2 s against a
5.18 MPa load, with and without the bypass valve.  A small palette PNG (about 30 kB).
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from PIL import Image  # noqa: E402

import hydrorig as hr  # noqa: E402
from hydrorig.analysis import step_metrics  # noqa: E402

OUT = Path(__file__).resolve().with_name("standard-test.png")


def main(out: Path = OUT) -> Path:
    runs = (
        ("without bypass", hr.simulate("standard-step", overrides={"bypass.enabled": False}), "#888888"),
        ("with bypass", hr.simulate("standard-step"), "#1f5fa8"),
    )
    fig, ax = plt.subplots(figsize=(7.0, 3.0), dpi=100)
    for label, r, colour in runs:
        m = step_metrics(r.t, r["motor_speed_rad_s"], t_step=2.0)
        ax.plot(
            r.t, r["motor_speed_rad_s"], color=colour, lw=1.4, label=f"{label}: overshoot {m.percent_overshoot:.0f} %"
        )
    r = runs[1][1]
    ax.plot(r.t, r["speed_cmd_rad_s"], color="k", lw=0.8, ls="--", label="command")
    ax.set_xlim(1.9, 2.5)
    ax.set_ylim(30, 135)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("motor speed [rad/s]")
    ax.set_title(
        f"hydrorig: the standard test (40 -> 100 rad/s at 2 s, 5.18 MPa), {r.scenario.params.name}", fontsize=9
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    buf.seek(0)
    Image.open(buf).convert("RGB").quantize(colors=64).save(out, optimize=True)
    return out


if __name__ == "__main__":
    p = main(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT)
    print(f"wrote {p} ({p.stat().st_size // 1024} kB)")
