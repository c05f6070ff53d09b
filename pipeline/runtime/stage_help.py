"""A stage's ``--help``: what it does, what it reads and writes, its settings and examples.

Built from what is there already, so it cannot drift: the stage module's docstring (purpose,
inputs, outputs), its config file ``conf/<name>.yaml`` (the groups of its defaults list with
their options, its top-level keys with their comments, and the example commands of its
header comment). Nothing is composed and no tracker starts; ``--hydra-help`` and
``--cfg job`` still give Hydra's own views.
"""

import re
from pathlib import Path

from pipeline.core.config import CONF_DIR

#: reST markup of the docstrings -> plain text: ``:func:`~a.b.c``` -> ``c``, ````x```` -> ``x``.
_ROLE = re.compile(r":\w+:`~?([^`]+)`")
_LITERAL = re.compile(r"``([^`]+)``")
#: A top-level ``key: value  # comment`` line of a config file.
_KEY = re.compile(r"^([A-Za-z_]\w*):\s*(.*?)\s*(?:#\s*(.*))?$")


def plain(doc: str) -> str:
    """A docstring as plain text: roles and literals unwrapped, a ``~`` path to its last part."""
    text = _ROLE.sub(lambda m: m.group(1).split(".")[-1], doc)
    return _LITERAL.sub(r"\1", text).strip()


def groups(config: str, conf_dir: Path = CONF_DIR) -> list[tuple[str, str, list[str]]]:
    """``(group, default, options)`` of every config group in the defaults list of ``config``.

    Schemas, ``_self_``, ``override`` entries and packages (``study@study``) are left out.
    """
    text = (conf_dir / f"{config}.yaml").read_text()
    found = []
    for line in text.split("defaults:", 1)[-1].splitlines()[1:]:
        if not line.startswith("  - "):
            break
        entry = line[4:].split("#", 1)[0].strip()
        if ":" not in entry or entry.startswith("override") or "@" in entry:
            continue
        group, default = (part.strip() for part in entry.split(":", 1))
        options = sorted(p.stem for p in (conf_dir / group).glob("*.yaml"))
        found.append((group, default, options))
    return found


def settings(config: str, conf_dir: Path = CONF_DIR) -> list[str]:
    """``key = value  # comment`` of the top-level keys of ``conf/<config>.yaml``.

    ``hydra`` and ``defaults`` are left out; a block's value is ``{...}``.
    """
    found = []
    for line in (conf_dir / f"{config}.yaml").read_text().splitlines():
        m = _KEY.match(line)
        if m and m.group(1) not in ("defaults", "hydra"):
            key, value, comment = m.groups()
            found.append(f"{key} = {value or '{...}'}" + (f"  # {comment}" if comment else ""))
    return found


def examples(config: str, conf_dir: Path = CONF_DIR) -> list[str]:
    """The commands of the config file's header comment (its ``#   python -m ...`` lines)."""
    header = []
    for line in (conf_dir / f"{config}.yaml").read_text().splitlines():
        if not line.startswith("#"):
            break
        header.append(line[1:].strip())
    return [line for line in header if line.startswith("python -m ")]


def stage_help(module: str, doc: str, config: str, conf_dir: Path = CONF_DIR) -> str:
    """The ``--help`` text of the stage ``module`` (docstring ``doc``, config ``config``)."""
    out = [f"usage: python -m {module} [KEY=VALUE ...]   (a sweep: -m KEY=A,B ...)", ""]
    out += [plain(doc), "", f"Config groups (GROUP=OPTION; conf/<group>/), conf/{config}.yaml:"]
    out += [f"  {g}={d}  (of {', '.join(o)})" for g, d, o in groups(config, conf_dir)]
    out += ["", "Settings (KEY=VALUE; nested keys as a.b=...):"]
    out += [f"  {line}" for line in settings(config, conf_dir)]
    shown = examples(config, conf_dir)
    if shown:
        out += ["", "Examples:", *(f"  {cmd}" for cmd in shown)]
    out += ["", "The whole composed config: --cfg job; Hydra's own help: --hydra-help"]
    return "\n".join(out)
