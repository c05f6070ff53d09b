"""The study's report: ``reports/index.md`` and everything beside it, from the artefacts.

:func:`write_report` reads the artefacts of the study (``conf/study.yaml``; every one is
checked present before anything is written, :func:`gather`) and writes into ``out_dir``:
``index.md`` (the numbers and the figures, in the paper's order; also as ``index.html``,
one page with the figures embedded), ``fig1_arenas.png``, ``fig2_trajectories.png``,
``fig3_skill_rf.png``, ``learning_curves.png``, ``agreement.png`` (+ ``agreement.csv`` for
``dvc plots``), ``transfer.png``, ``order.png`` and ``summary.json``. Runs no simulation.
"""

import logging
import math
import os
import shutil
from pathlib import Path
from typing import Any

from omegaconf import DictConfig

from pipeline.arena.layout import load_layout
from pipeline.core.config import CONF_DIR, load_group
from pipeline.core.io import atomic_path, save_csv, save_figure, save_json, save_text
from pipeline.core.paths import extract_dir, train_dir, transfer_dir, verify_dir
from pipeline.core.timings import load_metrics
from pipeline.mdp.rules import RULE_NAMES
from pipeline.report.h2 import (
    verdicts,
)
from pipeline.report.study import (
    AGREEMENT_BARS,
    agreement_figure,
    agreement_rows,
    arenas_figure,
    curves_figure,
    image_grid,
    skill_rf_grid,
)
from pipeline.report.tables import (
    index_html,
    markdown_table,
    read_curve,
    read_exits,
    read_json,
    transfer_table,
)
from pipeline.tracking import git_commit, run_link, stage_runs
from pipeline.transfer.order_report import order_table

log = logging.getLogger(__name__)

#: Columns of the Hypothesis 1 table (train stage ``metrics.json`` keys).
H1_COLUMNS = ("eval/success_rate", "eval/mean_steps", "train/steps", "train/wall_s")
#: Columns of the Hypothesis 2 table (see :data:`pipeline.report.study.AGREEMENT_BARS`).
H2_COLUMNS = ("arena", "agent", "skill", "rule", *AGREEMENT_BARS, "pi_m_success")
H2_LABELS = {
    **{column: label for column, (label, _) in AGREEMENT_BARS.items()},
    "pi_m_success": "pi_M success",
}


def gather(cfg: DictConfig) -> dict[str, Any]:
    """Every artefact the report reads, checked present before anything is written."""
    s, root = cfg.study, Path(cfg.artifacts)
    runs = [(arena, agent) for arena in s.arenas for agent in s.agents]
    cases = [(a, g, k) for a in s.arenas for g in s.skill_agents for k in s.skills]
    return {
        "train": {r: load_metrics(train_dir(*r, s.seed, root)) for r in runs},
        "curves": {r: read_curve(train_dir(*r, s.seed, root) / "learning_curve.csv") for r in runs},
        "verify": {c: read_json(verify_dir(*c, s.seed, root) / "verify.json") for c in cases},
        "exits": {
            c: read_exits(extract_dir(*c, s.seed, root) / "skill_rf.npz", RULE_NAMES) for c in cases
        },
        "transfer": read_json(transfer_dir(root) / "transfer.json"),
        "order": read_json(transfer_dir(root) / "order.json"),
        "runs": {stage: stage_runs(cfg.tracking, stage) for stage in ("train", "verify")},
    }


#: The column of the MLflow run that wrote a row (present when tracking is on).
RUN_LABEL = {"run": "MLflow run"}


def mlflow_cell(cfg: DictConfig, data: dict[str, Any], stage: str, out_dir: Path) -> str:
    """The MLflow run of ``stage`` that wrote ``out_dir``: a link (server) or its id; or ''."""
    found = data["runs"][stage].get(os.path.abspath(out_dir))
    return run_link(cfg.tracking, *found) if found else ""


def fig3_max_dots() -> int:
    """Exits drawn per panel of Fig. 3 at most: as in ``skill_rf.png``, from conf/extract.yaml."""
    from omegaconf import OmegaConf

    return int(OmegaConf.load(CONF_DIR / "extract.yaml").figure.max_dots)


def index_md(
    cfg: DictConfig, data: dict[str, Any], h2_rows: list[dict[str, Any]], verdict_md: str
) -> str:
    """``reports/index.md``: the study's numbers and figures."""
    s = cfg.study
    root = Path(cfg.artifacts)
    h1 = [{"arena": arena, "agent": agent, **m} for (arena, agent), m in data["train"].items()]
    for row in h1:
        where = train_dir(row["arena"], row["agent"], s.seed, root)
        row["run"] = mlflow_cell(cfg, data, "train", where)
    h2_rows = [  # copies: the caller's rows are also agreement.csv
        {**row, "run": mlflow_cell(cfg, data, "verify", verify_dir(*case, s.seed, root))}
        for row in h2_rows
        for case in [(row["arena"], row["agent"], row["skill"])]
    ]
    run_column = ["run"] if data["runs"]["train"] or data["runs"]["verify"] else []
    episodes = ", ".join(sorted({f"{m['eval/episodes']:.0f}" for m in data["train"].values()}))
    commit, dirty = git_commit()
    provenance = f"{commit or 'unknown'}{' (uncommitted changes)' if dirty else ''}"
    return "\n".join(
        [
            f"# {s.name}: one universal reward function, {len(s.arenas)} arenas",
            "",
            f"Study `conf/study.yaml` (experiment `{s.experiment}`, seed {s.seed}), "
            f"code at commit {provenance}. Regenerate with `dvc repro`.",
            "",
            "## Fig. 1: the arenas",
            "",
            "Start region dashed green, the light gold (its disc is `K_min`): the same reward "
            "and learner everywhere, only the arena differs.",
            "",
            "![arenas](fig1_arenas.png)",
            "",
            "## Hypothesis 1: the environment picks the skill",
            "",
            f"Greedy policy of each agent, {episodes} random starts per arena (fixed evaluation "
            "seed, the same starts for every agent).",
            "",
            markdown_table(h1, ["arena", "agent", *H1_COLUMNS, *run_column], RUN_LABEL),
            "",
            "### Fig. 2: greedy trajectories (green: reached the light, red: did not)",
            "",
            "![trajectories](fig2_trajectories.png)",
            "",
            "### Learning curves (solid: training episodes; dashed: greedy on validation starts)",
            "",
            "![learning curves](learning_curves.png)",
            "",
            "## Hypothesis 2: the skill's own RF",
            "",
            "Greedy actions of pi_M' (retrained on M' from scratch, per exit rule) against "
            "pi_M on the skill states: learned agreement (weighted by pi_M's visits, and "
            "uniform), the exact-model check (M estimated from pi_M's experience, M and M' "
            "solved exactly) and the success in M of pi_M' inside the skill with pi_M "
            "outside (`composite success`, next to pi_M's own). For the DQN the skill "
            "states are the skill observations (the predicate on the raw sensors), R' is the "
            "frozen network of pi_M and there is no exact model (n/a).",
            "",
            markdown_table(h2_rows, [*H2_COLUMNS, *run_column], {**H2_LABELS, **RUN_LABEL}),
            "",
            "![agreement](agreement.png)",
            "",
            "### The verdict: does pi_M' match pi_M where it matters?",
            "",
            f"Over seeds {list(s.seeds)}: every unit (arena x seed) compares pi_M' of each "
            "rule with pi_M against the simulator (one-step losses on pi_M's skill visits, "
            "rolled out exactly; the paired composite on the same starts) and with the "
            "noise floor, pi_M of another seed used inside the skill (judged by the same "
            "criteria as `floor`: what they make of the learner's own noise). Criteria and "
            "thresholds: `conf/verify.yaml` (`verdict`), docs/skills.md. The exact-model "
            "agreement checks that M' is built right; it says nothing of learned policies.",
            "",
            verdict_md,
            "",
            "### Fig. 3: the skill RF (dots: observed exits of M', coloured by their reward)",
            "",
            "![skill RF](fig3_skill_rf.png)",
            "",
            "## Transfer: which skills belong to their arena",
            "",
            "Success rate of the policy trained in one arena (rows) run in another (columns); "
            "framed: the arena it was trained in.",
            "",
            transfer_table(data["transfer"], list(s.arenas)),
            "",
            "![transfer](transfer.png)",
            "",
            "## Which environment teaches what",
            "",
            "Arena A is at least as good a teacher as B (A ⪰ B) when the policy trained in A "
            "succeeds in B no worse than B's own policy: the paired difference d of success "
            "on B's evaluation starts (A's policy - B's, seed by seed), with its bootstrap CI "
            "over seeds and starts, has its lower bound >= -margin (`order` in "
            "`conf/transfer.yaml`). Both ways: equivalent; neither: incomparable, each arena "
            "teaches something the other does not (or the data cannot tell). In the Hasse "
            "diagram a higher arena teaches all a lower one does; dashed: incomparable. How "
            "to read it: docs/order.md.",
            "",
            order_table(data["order"]),
            "",
            "![order](order.png)",
            "",
        ]
    )


def write_report(cfg: DictConfig) -> dict[str, Any]:
    """Write the report of the study into ``cfg.out_dir``; its ``summary.json`` keys."""
    s, root, out = cfg.study, Path(cfg.artifacts), Path(cfg.out_dir)
    data = gather(cfg)  # a missing artefact stops us before anything is written
    h2_summary, verdict_md, h2_figures = verdicts(cfg)
    layouts = [load_layout(load_group("arena", a)) for a in s.arenas]
    h2_rows = agreement_rows(data["verify"], list(RULE_NAMES))
    save_figure(out / "fig1_arenas.png", arenas_figure(layouts, float(cfg.rf.k_min)))
    trajectories = {
        (agent, arena): train_dir(arena, agent, s.seed, root) / "trajectories.png"
        for arena in s.arenas
        for agent in s.agents
    }
    save_figure(
        out / "fig2_trajectories.png",
        image_grid(trajectories, list(s.agents), list(s.arenas), "Fig. 2: greedy trajectories"),
    )
    exits = {
        (f"{agent} / {skill}", arena): data["exits"][(arena, agent, skill)]
        for agent in s.skill_agents
        for skill in s.skills
        for arena in s.arenas
    }
    by_name = {layout.name: layout for layout in layouts}
    save_figure(
        out / "fig3_skill_rf.png",
        skill_rf_grid(by_name, float(cfg.rf.k_min), exits, fig3_max_dots(), int(s.seed)),
    )
    save_figure(
        out / "learning_curves.png", curves_figure(data["curves"], list(s.arenas), list(s.agents))
    )
    save_figure(out / "agreement.png", agreement_figure(h2_rows))
    save_csv(out / "agreement.csv", h2_rows)
    for name in ("transfer.png", "order.png"):
        with atomic_path(out / name) as tmp:
            shutil.copyfile(transfer_dir(root) / name, tmp)
    summary = {
        **{
            f"h1/{a}/{g}/success_rate": m["eval/success_rate"]
            for (a, g), m in data["train"].items()
        },
        **{
            f"h2/{r['case']}/{column}": r[column]
            for r in h2_rows
            for column in ("agreement_visited", "exact_agreement_visited", "composite_success")
            if not math.isnan(r[column])  # a DQN has no exact model: no key, not NaN
        },
    }
    for name, fig in h2_figures.items():
        save_figure(out / name, fig)
    summary.update(h2_summary)
    save_json(out / "summary.json", summary)
    text = index_md(cfg, data, h2_rows, verdict_md)
    save_text(out / "index.md", text)
    save_text(out / "index.html", index_html(text, out, s.name))
    log.info("report of %s -> %s (and index.html)", s.name, out / "index.md")
    return summary
