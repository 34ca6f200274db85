"""The documentation: the site builds with ``mkdocs build --strict``, every ``.md``
name the code cites exists in ``docs/``, every ``seat-env`` command and option the
docs and the README show exists, and the README stays short."""

from __future__ import annotations

import contextlib
import io
import os
import re
import subprocess
import sys
from functools import lru_cache

import pytest

from conftest import ROOT

DOCS = ROOT / "docs"
#: ``.md`` names the code writes or ships beside itself: outputs and model cards, not formats.
OUTPUT_NAMES = {"report.md", "best.md", "MODEL_CARD.md", "ROBUST_MODEL_CARD.md", "README.md", "CHANGELOG.md"}


def test_the_site_builds_in_strict_mode(tmp_path):
    pytest.importorskip("mkdocs", reason="mkdocs is in the docs extra (pip install -e '.[docs]')")
    pytest.importorskip("material", reason="mkdocs-material is in the docs extra")
    pytest.importorskip("mkdocstrings_handlers.python", reason="mkdocstrings-python is in the docs extra")
    site = tmp_path / "site"
    res = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
                         cwd=ROOT, capture_output=True, text=True, timeout=300,
                         env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert res.returncode == 0, res.stderr[-3000:]
    api = (site / "api" / "index.html").read_text()
    assert "PlantParams" in api and "SeatSuspensionEnv" in api and "OnnxPolicy" in api     # mkdocstrings ran
    runs = (site / "formats" / "measured-runs" / "index.html").read_text()
    assert "urn:seat-env:schema:run-sidecar" in runs                                        # the schema shown
    assert (site / "results" / "paper-benchmark" / "index.html").is_file()


def _cited_md_names() -> dict[str, list[str]]:
    """``NAME.md`` -> the source files citing it, over the package's and the agents' sources."""
    cited: dict[str, list[str]] = {}
    for base in (ROOT / "seat_env", ROOT / "agents"):
        for py in sorted(base.rglob("*.py")) if base.is_dir() else []:
            for name in set(re.findall(r"[A-Za-z0-9_-]+\.md\b", py.read_text(encoding="utf-8"))):
                if name not in OUTPUT_NAMES:
                    cited.setdefault(name, []).append(str(py.relative_to(ROOT)))
    return cited


def test_every_md_name_the_code_cites_is_a_page_of_the_docs():
    cited = _cited_md_names()
    assert {"measured-runs.md", "plant-model.md", "diagnosis.md"} <= set(cited)
    pages = {p.name for p in DOCS.rglob("*.md")}
    missing = {name: files for name, files in cited.items() if name not in pages}
    assert not missing, f"cited but not in docs/: {missing}"


def test_the_readme_fits_on_a_few_screens():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 200, len(lines)
    for heading in ("## Two commands", "## Ten lines", "## The docs"):
        assert heading in lines


# ----------------------------------------------------------------------------- commands in the docs

def _documented_commands() -> list[tuple[str, str]]:
    """Every ``seat-env ...`` command line in the docs' and the README's code (blocks and
    inline spans): ``(where, text)``, continuation lines joined, comments dropped."""
    out = []
    for page in sorted(DOCS.rglob("*.md")) + [ROOT / "README.md"]:
        text = page.read_text(encoding="utf-8")
        spans = re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S)
        blocks = "\n".join(spans).replace("\\\n", " ")
        lines = [ln.split(" #", 1)[0] for ln in blocks.splitlines()]
        # a synopsis continues on indented lines
        joined: list[str] = []
        for ln in lines:
            if joined and ln.startswith(" ") and joined[-1].lstrip().startswith("seat-env "):
                joined[-1] += " " + ln.strip()
            else:
                joined.append(ln)
        prose = re.sub(r"```.*?```", "", text, flags=re.S)
        inline = re.findall(r"`(seat-env [^`]+)`", prose)
        for cmd in [ln.strip() for ln in joined] + inline:
            m = re.search(r"(?:^|[\s/])seat-env (.*)$", cmd)
            if m and not m.group(1).startswith(("<", "...")):
                out.append((page.name, m.group(1)))
    return out


@lru_cache(maxsize=None)
def _help(*argv: str) -> str:
    from seat_env.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), pytest.raises(SystemExit):
        main([*argv, "--help"])
    return buf.getvalue()


def test_every_documented_command_and_option_exists():
    commands = _documented_commands()
    assert len(commands) > 40
    known = set(re.findall(r"^    ([a-z][a-z-]+)(?= |$)", _help(), flags=re.M))
    assert {"simulate", "diagnose", "export-policy"} <= known
    wrong = []
    for where, text in commands:
        words = text.split()
        cmd = words[0]
        if cmd.startswith("-") or cmd.isupper():
            continue                                              # seat-env --version, seat-env COMMAND --help
        if cmd not in known:
            wrong.append(f"{where}: seat-env {cmd}: no such command")
            continue
        page = _help(cmd)
        for flag in set(re.findall(r"(?<![\w-])(--[a-z][a-z0-9-]*)", text)):
            if not re.search(rf"(?<![\w-]){re.escape(flag)}(?![\w-])", page):
                wrong.append(f"{where}: seat-env {cmd} {flag}: no such option")
        if cmd in ("benchmark", "bench") and len(words) > 1 and not words[1].startswith("-"):
            for which in words[1].split("|"):
                if which not in page:
                    wrong.append(f"{where}: seat-env {cmd} {which}: no such choice")
    assert not wrong, sorted(set(wrong))


def test_the_ten_lines_print_what_the_docs_say(capsys):
    """The README's example runs as shown and prints the figures the README and the 5-minute start quote."""
    pytest.importorskip("gymnasium")
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    start = (DOCS / "getting-started.md").read_text(encoding="utf-8")
    code = re.search(r"## Ten lines.*?```python\n(.*?)```", readme, flags=re.S).group(1)
    assert code in start                                            # one example, shown twice
    exec(compile(code, "README.md", "exec"), {})
    printed = capsys.readouterr().out.strip()
    assert re.fullmatch(r"TFE \d\.\d{3}, s_tx \d+\.\d mm", printed)
    assert f"prints `{printed}`" in readme and f"prints `{printed}`" in start


def test_every_member_the_api_page_lists_exists():
    """mkdocstrings leaves out a listed member that does not exist without a warning, so the
    API page's ``members:`` lists are checked against the modules here."""
    import importlib

    text = (DOCS / "api.md").read_text()
    blocks = re.findall(r"^::: (\S+)\n(?:    options:\n      members: \[([^\]]*)\])?", text, flags=re.M)
    assert len(blocks) > 20
    missing = [f"{mod}.{name.strip()}" for mod, members in blocks for name in members.split(",")
               if name.strip() and not hasattr(importlib.import_module(mod), name.strip())]
    assert not missing, missing
