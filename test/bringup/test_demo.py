"""uvms_bringup/demo.py: a second `make demo` replaces its own earlier runs, nothing else."""

from pathlib import Path

from uvms_bringup.demo import _replace_previous_runs


def test_an_earlier_demo_run_is_replaced_and_a_foreign_folder_is_kept(tmp_path: Path) -> None:
    earlier = tmp_path / "pse_c1"
    (earlier / "bag").mkdir(parents=True)
    (earlier / "logs").mkdir()
    (earlier / "metrics.json").write_text("{}")
    (earlier / "ee_error.png").write_bytes(b"png")
    foreign = tmp_path / "wpse_c1"
    foreign.mkdir()
    (foreign / "metrics.json").write_text("{}")
    (foreign / "my_notes.txt").write_text("keep me")
    empty = tmp_path / "proposed_c1"
    empty.mkdir()

    _replace_previous_runs(tmp_path, ["pse_c1", "wpse_c1", "proposed_c1", "proposed_c2"])

    assert not earlier.exists()
    assert (foreign / "my_notes.txt").read_text() == "keep me"
    assert empty.is_dir()
