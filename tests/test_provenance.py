"""Provenance of validation reports: the source commit, and the report files."""

import json
import subprocess

from wetmd.provenance import source_commit, write_report


def test_source_commit_is_head_inside_a_checkout_and_empty_outside(tmp_path):
    assert source_commit(tmp_path) == ""
    repo = tmp_path / "repo"
    repo.mkdir()
    git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git[:3] + ["init", "-q"], check=True)
    subprocess.run(git + ["commit", "-q", "--allow-empty", "-m", "x"], check=True)
    head = subprocess.run(git[:3] + ["rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    assert source_commit(repo) == head and len(head) >= 7


def test_write_report_writes_the_json_and_the_table(tmp_path, capsys):
    write_report(tmp_path, "study", {"commit": "abc", "value": 1.5}, ["# Study", "", "| a |"])
    assert json.loads((tmp_path / "study.json").read_text()) == {"commit": "abc", "value": 1.5}
    assert (tmp_path / "study.md").read_text() == "# Study\n\n| a |\n"
    assert capsys.readouterr().out == "# Study\n\n| a |\n"
