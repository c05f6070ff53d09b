"""The factors' figure: every factor x agent x rule, its paired success difference and CI."""

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402


def factors_figure(rows: Sequence[Mapping[str, Any]], summary: Mapping[str, Any]) -> Figure:
    """A forest plot per agent: d success [90 % CI] of each factor x rule, the margin shaded.

    ``rows`` are the verdict rows (factor, agent, rule, verdict); the numbers come from
    ``summary`` (``h2_ablation/<factor>/<agent>/<rule>/d_success[_lo|_hi]``, and the margins
    ``h2/<agent>/margins/success_margin`` when the study's report wrote them).
    """
    agents = list(dict.fromkeys(r["agent"] for r in rows))
    fig, axes = plt.subplots(
        1, len(agents), figsize=(6 * len(agents), 0.45 * len(rows) + 1.5), squeeze=False
    )
    for ax, agent in zip(axes[0], agents, strict=True):
        mine = [r for r in rows if r["agent"] == agent]
        for i, r in enumerate(mine):
            key = f"h2_ablation/{r['factor']}/{agent}/{r['rule']}"
            d, lo, hi = (summary[f"{key}/d_success{x}"] for x in ("", "_lo", "_hi"))
            colour = "tab:green" if r["verdict"] == "PASS" else "tab:red"
            ax.errorbar(d, i, xerr=[[d - lo], [hi - d]], fmt="o", color=colour, capsize=3)
        margin = summary.get(f"h2_ablation/calibration/{agent}/success_margin")
        if margin is not None:
            ax.axvspan(-margin, margin, color="0.9", zorder=0, label=f"margin +-{margin}")
            ax.legend(loc="lower left", fontsize=8)
        ax.axvline(0, color="0.5", lw=0.8)
        ax.set_yticks(range(len(mine)), [f"{r['factor']} / {r['rule']}" for r in mine])
        ax.invert_yaxis()
        ax.set_xlabel("paired success difference, composite - pi_M (90 % CI)")
        ax.set_title(f"{agent}: green PASS, red FAIL")
    fig.tight_layout()
    return fig
