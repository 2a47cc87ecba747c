"""compare's manifest (OUT/.twolink-files): only the comparison's own files in OUT are ever removed."""
from __future__ import annotations

import os

from orchestrator.cosim.outputs import OutputSet
from orchestrator.studies.compare import OUTPUT_PATTERNS


def commit_over(out, manifest: str, **owned) -> OutputSet:
    (out / OutputSet.MANIFEST).write_text(manifest)
    with OutputSet(out, **owned) as output:
        output.path("metrics.csv").write_text("new\n")
        output.commit()
    return output


def test_a_manifest_naming_files_outside_its_folder_removes_nothing_of_them(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    victim, absolute = tmp_path / "victim.txt", tmp_path / "abs.png"
    victim.write_text("mine")
    absolute.write_text("mine")
    (out / "fig9_link.png").symlink_to(absolute)
    (out / "figs").mkdir()
    (out / "fig6_old.png").write_text("a previous comparison's")
    lines = ["../victim.txt", str(absolute), "fig9_link.png", "figs", ".", "..", "fig6_old.png"]
    output = commit_over(out, "".join(f"{line}\n" for line in lines))
    assert victim.read_text() == "mine" and absolute.read_text() == "mine"
    assert os.path.islink(out / "fig9_link.png") and (out / "figs").is_dir()
    assert output.removed == [out / "fig6_old.png"] and not (out / "fig6_old.png").exists()
    assert output.refused == lines[:-1]
    assert (out / OutputSet.MANIFEST).read_text() == "metrics.csv\n"


def test_compare_removes_only_names_it_writes(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "metrics_tail-hold.csv").write_text("a previous comparison's")
    output = commit_over(out, "notes.txt\nmetrics_tail-hold.csv\n", owned=OUTPUT_PATTERNS)
    assert (out / "notes.txt").read_text() == "mine" and output.refused == ["notes.txt"]
    assert output.removed == [out / "metrics_tail-hold.csv"]
