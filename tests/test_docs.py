"""The README and docs/: the README short (about 200 lines, none over 200 characters), every relative link
of the README and the docs pointing at a file that exists (and at a heading of it, for an anchor), the
paper map generated from the current sources (tools/paper_map.py), the Performance table from the
committed bench result (tools/perf_table.py)."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = sorted((ROOT / "docs").glob("*.md"))
_LINK = re.compile(r"\]\(([^)\s]+)\)")


def _anchor(heading: str) -> str:
    """GitHub's anchor of a markdown heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def test_the_readme_is_short():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= 200, len(lines)
    long = [i + 1 for i, line in enumerate(lines) if len(line) > 200]
    assert not long, f"README lines over 200 characters: {long}"


def test_every_relative_link_points_at_a_file_and_heading_that_exist():
    assert len(DOCS) >= 10
    bad = []
    for page in [ROOT / "README.md", *DOCS]:
        for target in _LINK.findall(page.read_text()):
            if re.match(r"[a-z]+://", target):
                continue
            path, _, anchor = target.partition("#")
            file = (page.parent / path).resolve() if path else page
            if not file.exists():
                bad.append(f"{page.name}: {target} (no such file)")
            elif anchor and file.suffix == ".md":
                headings = [_anchor(h) for h in re.findall(r"^#+ (.*)$", file.read_text(), re.M)]
                if anchor not in headings:
                    bad.append(f"{page.name}: {target} (no such heading)")
    assert not bad, bad


def test_the_paper_map_is_generated_from_the_current_sources():
    res = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "paper_map.py"), "--check"], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    text = (ROOT / "docs" / "paper-map.md").read_text()
    for n in (4, 7, 19, 26, 27):  # the projection, the arm's feedback, the tangential laws
        assert f"- **({n})**\n  - `" in text, n


def test_the_performance_table_is_generated_from_the_committed_bench_result():
    res = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "perf_table.py"), "--check"], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    table = (ROOT / "docs" / "performance.md").read_text().split("<!-- bench table")[1]
    assert "Measured on 20" in table and "transport" in table  # says when and on what it was measured


def test_the_command_tables_are_generated_from_the_parser():
    res = subprocess.run(
        [sys.executable, str(ROOT / "tools" / "cli_table.py"), "--check"], capture_output=True, text=True
    )
    assert res.returncode == 0, res.stderr
    table = (ROOT / "docs" / "cli.md").read_text().split("<!-- command table")[1]
    for option in ("--transport", "--by-stamp", "--corners", "--param-type", "--once", "--hide-type"):
        assert option in table, option  # every option --help lists


def _shell_commands(text: str) -> list[str]:
    """The `./spfp ...` commands of a page's ```bash blocks, comments and shell plumbing cut off."""
    out, inside = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            inside = line.strip() == "```bash" and not inside
            continue
        if inside:
            for part in re.split(r"\s(?:&&|&|\|\||\||;)\s|\s&$", re.sub(r"\s+#.*$", "", line)):
                part = re.sub(r"\s[12]?>>?\s?\S+", "", part).strip()  # redirections
                if part.startswith("./spfp "):
                    out.append(part)
    return out


def test_every_spfp_command_of_the_readme_and_the_docs_parses_with_the_current_options():
    import shlex

    from spfp_bringup.cli import WRAPPER_COMMANDS, build_parser

    checked, bad = 0, []
    for page in [ROOT / "README.md", *DOCS]:
        for cmd in _shell_commands(page.read_text()):
            argv = shlex.split(cmd)[1:]
            if not argv or argv[0] in WRAPPER_COMMANDS or argv[0].startswith("_"):
                continue
            parser = build_parser()
            try:
                _, extra = parser.parse_known_args(argv)
            except SystemExit:
                extra = ["(argparse refused it)"]
            checked += 1
            if extra:
                bad.append(f"{page.name}: {cmd}: {extra}")
    assert checked >= 30, checked
    assert not bad, bad
