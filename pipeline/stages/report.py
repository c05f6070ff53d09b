"""The study's report: ``python -m pipeline.stages.report``.

Reads the artefacts of the study (``conf/study.yaml``) and writes into ``out_dir``
(``reports/``): ``index.md`` (the numbers and the figures, in the paper's order; also as
``index.html``, one page with the figures embedded, which MLflow's viewer shows as a page),
``fig1_arenas.png``, ``fig2_trajectories.png``, ``fig3_skill_rf.png``, ``learning_curves.png``,
``agreement.png`` (+ ``agreement.csv`` for ``dvc plots``), ``transfer.png``, ``order.png``
(the partial order over the arenas) and ``summary.json``. Runs no simulation; a missing
artefact names the stage to run.
"""

import logging
import math
import os
import shutil
from pathlib import Path
from typing import Any

import hydra
from omegaconf import DictConfig

from pipeline.arena.layout import load_layout
from pipeline.core.config import CONF_DIR, container, load_group
from pipeline.core.io import atomic_path, save_csv, save_figure, save_json, save_text
from pipeline.core.paths import extract_dir, train_dir, transfer_dir, verify_dir
from pipeline.mdp.rules import RULE_NAMES
from pipeline.report.h2 import (
    FLOOR,
    exit_points,
    exit_reading,
    judge,
    loss_visits,
    read_verified,
    reading,
    summary_keys,
    verdict_table,
)
from pipeline.report.study import (
    AGREEMENT_BARS,
    agreement_figure,
    agreement_rows,
    arenas_figure,
    curves_figure,
    image_grid,
    index_html,
    markdown_table,
    read_curve,
    read_exits,
    read_json,
    skill_rf_grid,
    transfer_table,
)
from pipeline.runtime.lifecycle import cli, run_or_exit, tracked_stage
from pipeline.skills.figures import exit_figure, loss_figure
from pipeline.skills.h2.verdict import Thresholds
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
        "train": {r: read_json(train_dir(*r, s.seed, root) / "metrics.json") for r in runs},
        "curves": {r: read_curve(train_dir(*r, s.seed, root) / "learning_curve.csv") for r in runs},
        "verify": {c: read_json(verify_dir(*c, s.seed, root) / "verify.json") for c in cases},
        "exits": {
            c: read_exits(extract_dir(*c, s.seed, root) / "skill_rf.npz", RULE_NAMES) for c in cases
        },
        "transfer": read_json(transfer_dir(root) / "transfer.json"),
        "order": read_json(transfer_dir(root) / "order.json"),
        "runs": {stage: stage_runs(cfg.tracking, stage) for stage in ("train", "verify")},
    }


def case_name(agent: str, skill: str, rule: str, skills: Any) -> str:
    """``<agent>/<rule>`` (``<agent>/<skill>/<rule>`` when the study has several skills)."""
    return f"{agent}/{rule}" if len(skills) == 1 else f"{agent}/{skill}/{rule}"


def verdicts(cfg: DictConfig) -> tuple[dict[str, Any], str, dict[str, Any]]:
    """The Hypothesis 2 verdict of every skill agent x skill x rule.

    Returns the ``summary.json`` keys, the markdown and the figures of the large one-step
    losses (file name -> figure), all read before anything is written.
    """
    from omegaconf import OmegaConf

    s, root = cfg.study, Path(cfg.artifacts)
    verify_cfg = OmegaConf.load(CONF_DIR / "verify.yaml")
    th = Thresholds(**container(verify_cfg.verdict))
    layouts = {a: load_layout(load_group("arena", a)) for a in s.arenas}
    judged, readings, summary, figures = {}, [], {}, {}
    for agent in s.skill_agents:
        for skill in s.skills:
            verified = read_verified(s, root, agent, skill)
            for rule in (*RULE_NAMES, FLOOR):
                case = case_name(agent, skill, rule, s.skills)
                v, rows = judge(verified, root, agent, skill, rule, th)
                judged[case] = v
                summary.update(summary_keys(f"h2/{case}", v))
                readings.append(reading(case, v, rows, th))
            name = f"h2_losses_{agent}_{skill}.png"
            visits = loss_visits(verified, [*RULE_NAMES, FLOOR])
            large = float(verify_cfg.h2.loss_large)
            title = f"{agent} / {skill}: skill visits of pi_M (seeds {list(s.seeds)})"
            figures[name] = loss_figure(layouts, float(cfg.rf.k_min), visits, large, title)
            readings.append(f"![large one-step losses, {agent} / {skill}]({name})")
            points = exit_points(verified, RULE_NAMES, large)
            for rule in RULE_NAMES:
                case = case_name(agent, skill, rule, s.skills)
                readings.append(exit_reading(case, {a: p[rule] for a, p in points.items()}))
            name = f"h2_exits_{agent}_{skill}.png"
            title = f"{agent} / {skill}: where pi_M' leaves the skill from its large losses"
            figures[name] = exit_figure(layouts, float(cfg.rf.k_min), points, title)
            readings.append(f"![R' at the exits of large losses, {agent} / {skill}]({name})")
    text = "\n\n".join([verdict_table(judged), *readings])
    return summary, text, figures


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


def run(cfg: DictConfig) -> dict[str, Any]:
    """Write the report of the study into ``out_dir``."""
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


@hydra.main(config_path="../../conf", config_name="report", version_base="1.3")
def main(cfg: DictConfig) -> None:
    """Hydra entry point."""
    run_or_exit(tracked_stage(run, "report", "summary.json"), cfg)


if __name__ == "__main__":
    cli(main)
