"""Build ``page.html``: the ``dvc plots show`` page with vega, vega-lite and vega-embed inline.

dvc's own page loads the three libraries from a CDN, so offline its plots are missing
without a word. This page carries their minified builds in ``<script>`` elements instead.
It leaves out dvc's ``{scripts}`` placeholder, so dvc adds no CDN ``<script src>`` of its
own, and keeps ``{plot_divs}`` (required) and ``{refresh_tag}``. Usage, from the
repository root (README.md next to this file)::

    npm pack vega@5.33.1 vega-lite@5.23.0 vega-embed@6.29.0
    python .dvc/plots/build_page.py vega-5.33.1.tgz vega-lite-5.23.0.tgz vega-embed-6.29.0.tgz

Standard library only: it runs before the project is installed.
"""

import json
import sys
import tarfile
from dataclasses import dataclass
from pathlib import Path

#: The packages, in the order the page must load them (vega-lite and vega-embed need vega).
PACKAGES = ("vega", "vega-lite", "vega-embed")
PAGE = Path(__file__).with_name("page.html")

HEAD = """<!DOCTYPE html>
<html lang="en">
<head>
    <meta charset="utf-8">
    {refresh_tag}
    <title>urf-pipeline: dvc plots</title>
    <!-- Built by .dvc/plots/build_page.py (see README.md there); do not edit by hand. -->
"""
TAIL = """    <script>
        // A plot that fails to render says so, instead of leaving a blank space.
        window.addEventListener("unhandledrejection", function (event) {
            var note = document.createElement("p");
            note.className = "plot-error";
            note.textContent = "A plot failed to render: " + event.reason;
            document.body.insertBefore(note, document.body.firstChild);
        });
    </script>
    <style>
        table {
            border-spacing: 15px;
        }
        .plot-error {
            color: #b00020;
            font-weight: bold;
        }
    </style>
</head>
<body>
    <noscript><p class="plot-error">The plots on this page need JavaScript.</p></noscript>
    {plot_divs}
</body>
</html>
"""
#: What dvc_render replaces in a template (dvc_render.html.HTML): the code must hold none.
PLACEHOLDERS = ("{scripts}", "{plot_divs}", "{refresh_tag}")


@dataclass(frozen=True)
class Script:
    """One package's minified browser build."""

    name: str
    version: str
    license: str
    code: str


def read_package(tarball: Path) -> Script:
    """The ``build/<name>.min.js`` of an ``npm pack`` tarball, with its name and version.

    The build's last line, ``//# sourceMappingURL=<name>.min.js.map``, is dropped: inline,
    there is no map beside the code for a browser's developer tools to fetch.
    """
    with tarfile.open(tarball) as tar:
        meta = json.load(tar.extractfile("package/package.json"))
        member = tar.extractfile(f"package/build/{meta['name']}.min.js")
        lines = member.read().decode("utf-8").rstrip().splitlines()
    if lines and lines[-1].startswith("//# sourceMappingURL="):
        lines.pop()
    return Script(meta["name"], meta["version"], meta["license"], "\n".join(lines))


def check(script: Script) -> None:
    """Refuse code that would end its ``<script>`` early or that dvc would rewrite."""
    for text in ("</script", "<!--", *PLACEHOLDERS):
        if text in script.code.lower():
            raise ValueError(f"{script.name} {script.version} contains {text!r}")


def render(scripts: list[Script]) -> str:
    """The page: the head, each script inline after a comment naming it, the body."""
    names = [s.name for s in scripts]
    if names != list(PACKAGES):
        raise ValueError(f"need the packages {list(PACKAGES)} in this order, got {names}")
    parts = [HEAD]
    for s in scripts:
        check(s)
        parts.append(f"    <!-- {s.name} {s.version} ({s.license}), build/{s.name}.min.js -->\n")
        parts.append(f"    <script>\n{s.code.rstrip()}\n    </script>\n")
    parts.append(TAIL)
    return "".join(parts)


def main(argv: list[str]) -> None:
    """Write :data:`PAGE` from the three tarballs named in ``argv``."""
    if len(argv) != len(PACKAGES):
        sys.exit(__doc__)
    scripts = [read_package(Path(arg)) for arg in argv]
    scripts.sort(key=lambda s: PACKAGES.index(s.name) if s.name in PACKAGES else len(PACKAGES))
    PAGE.write_text(render(scripts), encoding="utf-8")
    print(f"{PAGE}: {', '.join(f'{s.name} {s.version}' for s in scripts)}")


if __name__ == "__main__":
    main(sys.argv[1:])
