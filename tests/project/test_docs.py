"""The docs a newcomer reads hold: every code fence closes, every model, command, make
target and config is in the README, every command has help with an example, and the
version history is in CHANGELOG.md."""

from __future__ import annotations

import re
import subprocess

import pytest
from click.testing import CliRunner

import balancecli
from balancecli.cli import main

from ..conftest import CONFIGS, ROOT

README = (ROOT / "README.md").read_text()
DOCS = [ROOT / "README.md", ROOT / "CHANGELOG.md", *sorted((ROOT / "docs").glob("*.md"))]


def section(text: str, heading: str) -> str:
    """The text of the ``## heading...`` section, up to the next ``## ``."""
    start = next(m.end() for m in re.finditer(r"^## (.*)$", text, re.M)
                 if m.group(1).startswith(heading))
    end = text.find("\n## ", start)
    return text[start:end if end >= 0 else len(text)]


def unclosed_fence(text: str) -> str | None:
    """The first fence that does not close as it should, as 'line N: ...', or None. A
    fence opens with ``` and an optional language and closes with a bare ```."""
    opened = None
    for n, line in enumerate(text.splitlines(), 1):
        fence = line.strip()
        if not fence.startswith("```"):
            continue
        if opened is None:
            opened = n
        elif fence != "```":
            return f"line {n}: {fence!r} opens a block inside the one of line {opened}"
        else:
            opened = None
    return None if opened is None else f"line {opened}: the block never closes"


def test_the_fence_checker_finds_an_unclosed_block():
    assert unclosed_fence("```\na\n```\ntext\n```python\nb\n") == ("line 5: the block "
                                                                  "never closes")
    assert unclosed_fence("```\na\n```python\n```\n").startswith("line 3: '```python'")
    assert unclosed_fence("```yaml\na: 1\n```\n  ```\n  x\n  ```\n") is None


@pytest.mark.parametrize("path", DOCS, ids=lambda p: p.name)
def test_every_code_fence_closes(path):
    assert unclosed_fence(path.read_text()) is None, path


def test_every_model_is_in_the_readme_models_table():
    rows = [ln for ln in section(README, "Models").splitlines() if ln.startswith("| `")]
    named = {re.match(r"\| `([^`]+)`", row).group(1) for row in rows}
    assert set(balancecli.models()) <= named, set(balancecli.models()) - named


def test_every_command_has_help_and_is_in_readme():
    commands = section(README, "Commands")
    for name in main.commands:
        result = CliRunner().invoke(main, [name, "--help"], prog_name="balance")
        assert result.exit_code == 0
        assert "Example" in result.output
        assert re.search(rf"^balance {name}\b", commands, re.M), name


def make_targets() -> set[str]:
    """Every target the Makefile defines, as make itself reads it (its database)."""
    done = subprocess.run(["make", "-C", str(ROOT), "-pqR", "--no-print-directory"],
                          capture_output=True, text=True)  # -q: nothing runs
    return set(re.findall(r"^([A-Za-z0-9][A-Za-z0-9_.-]*):(?!=)", done.stdout, re.M))


def test_every_make_target_in_the_readme_exists():
    named = set(re.findall(r"\bmake ([a-z][A-Za-z0-9-]*)", README))
    assert {"demo", "test", "zhang2018-fig3"} <= named
    assert named <= make_targets(), named - make_targets()


def test_every_config_has_its_make_target_in_the_readme():
    for config in CONFIGS.rglob("*.yaml"):
        target = f"{config.parent.name}-{config.stem}"
        assert f"`make {target}`" in section(README, "Make targets"), target


def test_readme_starts_with_the_two_commands():
    lines = [ln.strip() for ln in README.splitlines()]
    first_code = lines[lines.index("```") + 1:lines.index("```") + 3]
    assert first_code[0].startswith("make demo")
    assert first_code[1].startswith("make test")


def test_ci_runs_the_readme_test_command():
    assert "make test" in (ROOT / ".ci" / "run").read_text()


def test_python_api_is_documented():
    api = section(README, "Python API")
    for fn in ("rightmost_root", "neutral_bound", "count_unstable", "spectral_abscissa"):
        assert f"balancecli.{fn}" in api, fn
    for name in balancecli.models():
        assert f'balancecli.model("{name}"' in api, name


def test_the_history_is_in_the_changelog_newest_first():
    assert "What changed" not in README
    changelog = (ROOT / "CHANGELOG.md").read_text()
    headings = re.findall(r"^## (\S+)", changelog, re.M)
    if headings[0] == "Unreleased":  # what main has beyond the last version
        headings = headings[1:]
    versions = [tuple(int(x) for x in h.split(".")) for h in headings]
    assert versions == sorted(versions, reverse=True) and len(set(versions)) == len(versions)
    assert ".".join(map(str, versions[0])) == balancecli.__version__
