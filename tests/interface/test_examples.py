"""The package carries the example configs and the errata: a wheel ships them, and
``balance examples DIR`` writes them into a folder where the configs and ``balance
report`` run as in the checkout."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile

import pytest
from click.testing import CliRunner

from balancecli.cli import main
from balancecli.examples import example_files

from ..conftest import CONFIGS, ROOT

EXAMPLES = sorted([*(str(p.relative_to(ROOT)) for p in CONFIGS.rglob("*.yaml")),
                   *(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))])
"""What a user of the installed package gets: every config and doc of the checkout."""


def balance(*args):
    return CliRunner().invoke(main, [str(a) for a in args], prog_name="balance")


def test_the_package_resources_are_the_checkouts_files():
    files = example_files()
    assert sorted(files) == EXAMPLES
    assert "docs/deviations.md" in files  # the errata, which balance report renders
    for rel, resource in files.items():
        assert resource.read_bytes() == (ROOT / rel).read_bytes(), rel


def test_examples_write_a_folder_where_the_configs_and_the_report_run(tmp_path, monkeypatch):
    folder = tmp_path / "mine"
    result = balance("examples", folder)
    assert result.exit_code == 0, result.output
    assert result.output.startswith(f"wrote {len(EXAMPLES)} files into {folder}")
    written = sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())
    assert written == EXAMPLES
    assert all((folder / rel).read_bytes() == (ROOT / rel).read_bytes() for rel in EXAMPLES)

    monkeypatch.chdir(folder)  # as a user would: edit a config, run it, then the report
    mine = folder / "configs" / "zhang2018" / "fig3.yaml"  # (a result made with --set is
    text = mine.read_text()  # another config's: the report lists it as to be made again)
    mine.write_text(text.replace("num: 401}", "num: 21}", 1).replace("num: 401}", "num: 11}", 1)
                    .replace("values: [-0.2, 0.0, 0.2, 0.4, 0.6, 0.8]", "values: [0.6]"))
    assert mine.read_text().count("num: 21}") == 1 and "values: [0.6]" in mine.read_text()
    result = balance("chart", "configs/zhang2018/fig3.yaml", "-q")
    assert result.exit_code == 0, result.output
    assert (folder / "outputs" / "zhang2018" / "fig3.h5").is_file()
    result = balance("report")
    assert result.exit_code == 0, result.output
    configs = sum(rel.startswith("configs/") for rel in EXAMPLES)
    assert result.output.strip() == (f"wrote {folder / 'outputs' / 'report.html'} with 1 items "
                                     f"({configs - 1} configs without a result: see the page)")
    page = (folder / "outputs" / "report.html").read_text()
    assert '<h2 id="errata">' in page and "docs/deviations.md not found" not in page
    assert "<code>balance hopf configs/zhang2018/table2.yaml</code>" in page  # no Makefile here
    assert "<code>balance tau-crit configs/stick/critical.yaml</code>" in page


def test_examples_never_replace_a_file_without_force(tmp_path):
    assert balance("examples", tmp_path).exit_code == 0
    mine = tmp_path / "configs" / "zhang2018" / "fig3.yaml"
    mine.write_text("title: my own\n")
    result = balance("examples", tmp_path)
    assert result.exit_code == 2
    assert result.output == (f"Error: DIR: {len(EXAMPLES)} of the {len(EXAMPLES)} example "
                             f"files exist already in {tmp_path} (e.g. "
                             f"{tmp_path / 'configs' / 'anklehip' / 'basin-push.yaml'}); "
                             f"--force replaces them\n")
    assert mine.read_text() == "title: my own\n"
    assert balance("examples", tmp_path, "--force").exit_code == 0
    assert mine.read_bytes() == (CONFIGS / "zhang2018" / "fig3.yaml").read_bytes()


@pytest.mark.parametrize("where, line", [
    ("afile", "Error: DIR: {p} is a file, not a folder"),
    ("afile/sub", "Error: DIR: cannot write to {p}/configs/anklehip: Not a directory"),
])
def test_an_unwritable_folder_is_one_line(tmp_path, where, line):
    (tmp_path / "afile").write_text("")
    result = balance("examples", tmp_path / where)
    assert result.exit_code == 2
    assert result.output == line.format(p=tmp_path / where) + "\n"


@pytest.mark.slow
def test_the_wheel_carries_the_configs_the_docs_and_every_module(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path),
                    str(ROOT)], check=True, capture_output=True)
    (wheel,) = tmp_path.glob("balancecli-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for rel in EXAMPLES:
        assert f"balancecli/examples/{rel}" in names, rel
    for module in (ROOT / "balancecli").rglob("*.py"):
        assert str(module.relative_to(ROOT)) in names, module

    # the package as the wheel installs it, first on the path: examples from its resources
    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    code = ("import sys; from balancecli import examples, cli; print(examples.shipped('docs'));"
            " cli.main(['examples', sys.argv[1]])")
    done = subprocess.run([sys.executable, "-c", code, str(tmp_path / "mine")], text=True,
                          capture_output=True, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(site)})
    assert done.stdout.splitlines()[0] == str(site / "balancecli" / "examples" / "docs"), done
    written = sorted(str(p.relative_to(tmp_path / "mine"))
                     for p in (tmp_path / "mine").rglob("*") if p.is_file())
    assert written == EXAMPLES
