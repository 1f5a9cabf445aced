"""Output folders: mascot replaces only what it wrote, atomically, and refuses the rest."""

import json
import os
from pathlib import Path

import pytest

from mascot.errors import ConfigError
from mascot.run.folders import MARKER, check_output_folder, is_mascot_folder, staged_folder


def write_run(folder: Path, text: str = "new") -> None:
    with staged_folder(folder, kind="run", scenario_sha256="abc") as tmp:
        (tmp / "metrics.json").write_text(text)
        (tmp / "plots").mkdir()
        (tmp / "plots" / "a.png").write_bytes(b"png")


def test_a_run_folder_is_marked_with_what_it_holds(tmp_path):
    write_run(tmp_path / "run")
    marker = json.loads((tmp_path / "run" / MARKER).read_text())
    assert marker["kind"] == "run" and marker["scenario_sha256"] == "abc"
    assert marker["files"] == ["metrics.json", "plots", "plots/a.png"]
    assert is_mascot_folder(tmp_path / "run", "run")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no staging folder left


def test_a_mascot_folder_is_replaced_whole(tmp_path):
    write_run(tmp_path / "run", "old")
    write_run(tmp_path / "run", "new")
    assert (tmp_path / "run" / "metrics.json").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


@pytest.mark.parametrize("user_file", ["notes.txt", "plots/mine.png"])
def test_a_file_mascot_did_not_write_is_never_deleted(tmp_path, user_file):
    write_run(tmp_path / "run")
    (tmp_path / "run" / user_file).write_text("mine")
    with pytest.raises(ConfigError, match="did not write.*--overwrite"):
        write_run(tmp_path / "run")
    assert (tmp_path / "run" / user_file).read_text() == "mine"
    with staged_folder(tmp_path / "run", kind="run", overwrite=True) as tmp:
        (tmp / "metrics.json").write_text("forced")
    assert not (tmp_path / "run" / user_file).exists()


def test_a_user_folder_is_refused_unless_overwrite(tmp_path):
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "thesis.pdf").write_bytes(b"%PDF")
    with pytest.raises(ConfigError, match="thesis.pdf"):
        check_output_folder(tmp_path / "data")
    check_output_folder(tmp_path / "data", overwrite=True)
    assert (tmp_path / "data" / "thesis.pdf").exists()  # checking deletes nothing


def test_an_empty_folder_may_be_used(tmp_path):
    (tmp_path / "empty").mkdir()
    write_run(tmp_path / "empty")
    assert is_mascot_folder(tmp_path / "empty")


def test_a_failed_block_keeps_the_old_folder_and_leaves_no_staging(tmp_path):
    write_run(tmp_path / "run", "old")
    with pytest.raises(RuntimeError):
        with staged_folder(tmp_path / "run", kind="run") as tmp:
            (tmp / "metrics.json").write_text("half")
            raise RuntimeError("simulation failed")
    assert (tmp_path / "run" / "metrics.json").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_protected_folders_are_refused_even_with_overwrite(tmp_path, monkeypatch):
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    monkeypatch.setenv("HOME", str(tmp_path))
    for target in (Path("."), Path(".."), tmp_path, Path("/")):
        with pytest.raises(ConfigError, match="never replaces"):
            check_output_folder(target, overwrite=True)


def test_a_file_or_a_path_under_a_file_is_refused(tmp_path):
    (tmp_path / "f.txt").write_text("x")
    with pytest.raises(ConfigError, match="is a file"):
        check_output_folder(tmp_path / "f.txt", overwrite=True)
    with pytest.raises(ConfigError, match="lies under"):
        check_output_folder(tmp_path / "f.txt" / "run", overwrite=True)


def test_an_unwritable_place_is_refused(tmp_path):
    if os.geteuid() == 0:  # root writes through permissions: use a read-only file system
        target = Path("/proc/mascot-run")
    else:
        (tmp_path / "ro").mkdir(mode=0o500)
        target = tmp_path / "ro" / "run"
    with pytest.raises(ConfigError, match="cannot write"):
        check_output_folder(target)
