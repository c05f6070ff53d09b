"""``dvc plots show`` as a user sees it: the project's plots, drawn offline by its own page.

The fixture is a tiny git + DVC repository: the project's ``.dvc/config`` and
``.dvc/plots/``, a ``dvc.yaml`` with the project's ``plots:`` and nothing else, and small
hand-made files at the paths those plots read.
"""

import csv
import importlib.util
import os
import re
import shutil
import subprocess
import sys
from html import unescape
from html.parser import HTMLParser
from pathlib import Path

import matplotlib.pyplot as plt
import pytest
import yaml

from pipeline.core.config import CONF_DIR
from pipeline.core.paths import train_dir

REPO = CONF_DIR.parent
PLOTS_DIR = REPO / ".dvc/plots"
LIBRARIES = {"vega": ".vega={}", "vega-lite": ".vegaLite={}", "vega-embed": ".vegaEmbed="}


def run(cwd: Path, *args: str, timeout: float = 120) -> str:
    """Run a command in ``cwd`` with this interpreter's tools first on PATH; its stdout."""
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    done = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{' '.join(args)} failed:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def project_plots() -> list:
    """The ``plots:`` of the project's dvc.yaml."""
    return yaml.safe_load((REPO / "dvc.yaml").read_text())["plots"]


def plot_files(plots: list) -> tuple[set[str], set[str]]:
    """The data files (CSV) and the images the ``plots:`` of dvc.yaml read."""
    data, images = set(), set()
    for entry in plots:
        if isinstance(entry, str):
            images.add(entry)
        else:
            (definition,) = entry.values()
            data.update(definition["y"])
    return data, images


def write_learning_curve(path: Path, steps: int, power: float = 1.0) -> None:
    """A learning_curve.csv like the train stage's (greedy success only every other row);
    ``power`` bends the curve, so that runs drawn together can be told apart."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["step", "train/success_rate", "train/greedy_success_rate"])
        for n in range(1, 11):
            rate = (n / 10) ** power
            out.writerow([n * steps / 10, rate, rate if n % 2 else "nan"])


def write_agreement(path: Path) -> None:
    """A reports/agreement.csv like the report stage's (NaN where a DQN has no model)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["case", "agreement_visited", "exact_agreement_visited"])
        for arena in ("obstacles", "wall_hole", "corridor"):
            for agent, exact in (("qlearning", 0.97), ("dqn", "nan")):
                for rule in ("paper", "exit_value"):
                    out.writerow([f"{arena}/{agent}/near_obstacle/{rule}", 0.7, exact])


def write_image(path: Path) -> None:
    """A small PNG."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig = plt.figure(figsize=(1, 1))
    fig.savefig(path, dpi=20)
    plt.close(fig)


@pytest.fixture(scope="module")
def plots_repo(tmp_path_factory) -> Path:
    """A git + DVC repository with the project's plot setup and hand-made plot data."""
    root = tmp_path_factory.mktemp("plots")
    shutil.copytree(PLOTS_DIR, root / ".dvc/plots")
    shutil.copy2(REPO / ".dvc/config", root / ".dvc/config")
    plots = project_plots()
    (root / "dvc.yaml").write_text(yaml.safe_dump({"plots": plots}, sort_keys=False))
    data, images = plot_files(plots)
    for i, name in enumerate(sorted(data)):
        if name.endswith("learning_curve.csv"):
            steps = 300_000 if "-dqn-" in name else 1_000_000
            write_learning_curve(root / name, steps, power=0.5 + 0.25 * (i % 9))
        else:
            write_agreement(root / name)
    for name in images:
        write_image(root / name)
    run(root, "git", "init", "-q")
    return root


@pytest.fixture(scope="module")
def page(plots_repo: Path) -> Path:
    """``dvc_plots/index.html`` as plain ``dvc plots show`` writes it."""
    run(plots_repo, sys.executable, "-m", "dvc", "plots", "show")
    return plots_repo / "dvc_plots/index.html"


class Scripts(HTMLParser):
    """The ``<script>`` elements of a page: their ``src`` (or None) and their text."""

    def __init__(self) -> None:
        super().__init__()
        self.scripts: list[tuple[str | None, str]] = []
        self.meta: list[dict[str, str | None]] = []
        self._open = False

    def handle_starttag(self, tag: str, attrs: list) -> None:
        if tag == "script":
            self.scripts.append((dict(attrs).get("src"), ""))
            self._open = True
        elif tag == "meta":
            self.meta.append(dict(attrs))

    def handle_endtag(self, tag: str) -> None:
        self._open = self._open and tag != "script"

    def handle_data(self, data: str) -> None:
        if self._open:
            src, text = self.scripts[-1]
            self.scripts[-1] = (src, text + data)


def parse(path: Path) -> Scripts:
    parser = Scripts()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def vega_plot_count() -> int:
    return sum(not isinstance(entry, str) for entry in project_plots())


def test_plots_show_uses_the_projects_page_and_loads_nothing_from_a_network(page):
    found = parse(page)
    assert found.scripts, "no scripts at all: the vega plots cannot render"
    assert [src for src, _ in found.scripts if src is not None] == []  # no CDN, no src
    assert "cdn.jsdelivr.net" not in page.read_text(encoding="utf-8")
    inline = "".join(text for _, text in found.scripts)
    for library, defines in LIBRARIES.items():
        assert defines in inline, f"{library} is not inline"
    assert {"charset": "utf-8"} in found.meta


def test_every_vega_plot_of_dvc_yaml_is_on_the_page(page):
    assert page.read_text(encoding="utf-8").count("vegaEmbed('#") == vega_plot_count()


def test_the_learning_curves_are_one_plot_per_agent_over_every_arena_and_seed_of_the_study():
    study = yaml.safe_load((CONF_DIR / "study.yaml").read_text())
    plots = {
        name: definition
        for entry in project_plots()
        if not isinstance(entry, str)
        for name, definition in entry.items()
    }
    for agent in study["agents"]:
        curves = plots[f"learning_curves_{agent}"]
        runs = [train_dir(a, agent, seed) for a in study["arenas"] for seed in study["seeds"]]
        assert curves["y"] == {
            f"{run.as_posix()}/learning_curve.csv": "train/success_rate" for run in runs
        }
        assert curves["template"] == "learning_curves"  # a colour per run: .dvc/plots/
        assert "seed 0" not in curves["title"]  # it draws them all


def plot_dom(dom: str, plot: str) -> str:
    """The part of a dumped DOM inside the ``<div>`` of one plot (dvc names it by its id)."""
    start = dom.index(f'<div id="{plot}"')
    end = dom.find('<div id="', start + 1)
    return dom[start : end if end > 0 else len(dom)]


def line_colours(svg: str) -> dict[str, list[str]]:
    """Run (from each line's aria-label) -> the stroke colours of its lines in an SVG."""
    colours: dict[str, list[str]] = {}
    for path in re.findall(r'<path [^>]*aria-roledescription="line mark"[^>]*>', svg):
        run = re.search(r"run: ([^;\"]+)", path).group(1)
        colours.setdefault(run, []).append(re.search(r'stroke="([^"]+)"', path).group(1))
    return colours


def svg_texts(dom: str) -> list[str]:
    """The text of every SVG ``<text>`` of a dumped DOM (legends, axes, titles)."""
    return [unescape(t) for t in re.findall(r"<text[^>]*>([^<]*)</text>", dom)]


def browser() -> str | None:
    """A headless Chromium on PATH, if any."""
    return next(filter(None, map(shutil.which, ("chromium", "chromium-headless-shell"))), None)


needs_browser = pytest.mark.skipif(
    browser() is None, reason="no chromium / chromium-headless-shell on PATH"
)


def draw(page: Path, tmp: Path, *action: str) -> str:
    """The DOM of ``page`` after headless Chromium, with every request failing, ran it.

    With ``URF_SCREENSHOTS`` set (a folder, e.g. ``docs/figures``) it also saves the page
    as ``dvc_plots.png`` there, the screenshot docs/running.md shows.
    """
    folder = os.environ.get("URF_SCREENSHOTS")
    if folder and not action:
        draw(page, tmp, "--window-size=1400,1800",
             f"--screenshot={Path(folder).resolve() / 'dvc_plots.png'}")  # fmt: skip
    return run(
        page.parent,
        browser(),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        f"--user-data-dir={tmp / 'profile'}",
        "--proxy-server=127.0.0.1:9",  # every network request fails
        "--virtual-time-budget=10000",
        *(action or ("--dump-dom",)),
        page.as_uri(),
        timeout=120,
    )


@pytest.fixture(scope="module")
def drawn(page, tmp_path_factory) -> str:
    """The page's DOM once a browser without network has drawn it."""
    return draw(page, tmp_path_factory.mktemp("browser"))


@needs_browser
def test_a_browser_without_network_draws_every_vega_plot(drawn):
    assert drawn.count('class="marks"') == vega_plot_count()  # an svg or canvas per plot
    assert 'class="plot-error">A plot failed' not in drawn


@needs_browser
def test_each_run_and_case_is_named_in_full_in_the_drawn_plots(plots_repo, drawn):
    texts = svg_texts(drawn)
    assert not [t for t in texts if "…" in t], "a label was cut off"
    curves = [name for name in plot_files(project_plots())[0] if name.endswith("curve.csv")]
    assert {run_label(Path(name).parent) for name in curves} <= set(texts)  # legends: the runs
    with (plots_repo / "reports/agreement.csv").open() as f:
        assert {row["case"] for row in csv.DictReader(f)} <= set(texts)


@needs_browser
def test_the_learning_curves_draw_each_run_of_the_agent_as_one_line_in_its_own_colour(drawn):
    study = yaml.safe_load((CONF_DIR / "study.yaml").read_text())
    for agent in study["agents"]:
        colours = line_colours(plot_dom(drawn, f"learning_curves_{agent}"))
        runs = {run_label(train_dir(a, agent, s)) for a in study["arenas"] for s in study["seeds"]}
        assert set(colours) == runs
        assert all(len(lines) == 1 for lines in colours.values())
        assert len({lines[0] for lines in colours.values()}) == len(runs)


def run_label(run: Path) -> str:
    """A learning curve's legend entry: ``<arena>/<agent>-seed<seed>``, its run's last two dirs."""
    return "/".join(run.parts[-2:])


def load_builder():
    spec = importlib.util.spec_from_file_location("build_page", PLOTS_DIR / "build_page.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_page_builder_refuses_code_that_would_end_its_script_early():
    build = load_builder()
    scripts = [build.Script(name, "1.0.0", "BSD-3-Clause", "var x = 1;") for name in build.PACKAGES]
    page = build.render(scripts)
    assert "{plot_divs}" in page and "{scripts}" not in page
    bad = build.Script("vega", "1.0.0", "BSD-3-Clause", 'var s = "</script>";')
    with pytest.raises(ValueError, match="vega 1.0.0 contains '</script'"):
        build.render([bad, *scripts[1:]])
    with pytest.raises(ValueError, match="need the packages"):
        build.render(scripts[::-1])
