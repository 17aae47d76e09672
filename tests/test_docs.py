"""Every command has help with an example and is documented in the README."""

from __future__ import annotations

from click.testing import CliRunner

from balancecli.cli import main

from .conftest import ROOT


def test_every_command_has_help_and_is_in_readme():
    readme = (ROOT / "README.md").read_text()
    for name in main.commands:
        result = CliRunner().invoke(main, [name, "--help"], prog_name="balance")
        assert result.exit_code == 0
        assert "Example" in result.output
        assert f"balance {name}" in readme, name


def test_readme_starts_with_the_two_commands():
    lines = [ln.strip() for ln in (ROOT / "README.md").read_text().splitlines()]
    first_code = lines[lines.index("```") + 1:lines.index("```") + 3]
    assert first_code[0].startswith("make demo")
    assert first_code[1].startswith("make test")


def test_ci_runs_the_readme_test_command():
    assert "make test" in (ROOT / ".ci" / "run").read_text()


def test_python_api_is_documented():
    readme = (ROOT / "README.md").read_text()
    for fn in ("rightmost_root", "neutral_bound", "count_unstable", "spectral_abscissa"):
        assert f"balancecli.{fn}" in readme, fn
