"""tolerance(): the milling-tolerance study of a design folder (docs/tolerance.md)."""
import json
import os
import subprocess

import pytest

import caustic

pytestmark = pytest.mark.skipif(not caustic.has_tolerance, reason="built without tolerance/")

SMALL = dict(trials=6, sweep_mm=[], sensitivity_regions=0, noise_floor_renders=0)


@pytest.fixture
def design_dir(design_scene, tmp_path):
    out = tmp_path / "design"
    caustic.design(design_scene, out, optimizer={"iterations": 10})
    return out


def test_zero_error_changes_nothing_and_errors_do(design_dir, tmp_path):
    calls = []
    report = caustic.tolerance(design_dir, tmp_path / "report", precision_mm=[0.0, 0.5],
                               progress=lambda done, total, phase: calls.append((done, total)),
                               **SMALL)
    zero, coarse = report["studies"]
    assert zero["precision_mm"] == 0 and coarse["precision_mm"] == 0.5
    # The same light samples for the nominal and every trial: no error, no difference.
    assert zero["summary"]["relrms_nominal"]["max"] == 0
    assert coarse["summary"]["relrms_nominal"]["min"] > 0
    assert report == json.loads((tmp_path / "report/report.json").read_text())
    assert (tmp_path / "report/report.html").exists()
    assert calls and calls[-1][0] == calls[-1][1]


def test_same_report_as_the_command_line(design_dir, tmp_path):
    exe = os.environ.get("CAUSTIC_BIN")
    if not exe:
        pytest.skip("CAUSTIC_BIN not set (ctest sets it)")
    subprocess.run([exe, "tolerance", str(design_dir), "-o", str(tmp_path / "cli"),
                    "--precision", "0.05", "--trials", "6", "--sweep", "none",
                    "--sensitivity-regions", "0", "--noise-floor", "0", "--no-progress"],
                   check=True, capture_output=True)
    caustic.tolerance(design_dir, tmp_path / "py", precision_mm=0.05, **SMALL)
    assert ((tmp_path / "cli/report.json").read_bytes()
            == (tmp_path / "py/report.json").read_bytes())


def test_cancel_raises_cancelled_and_bad_keywords_name_the_key(design_dir, tmp_path):
    with pytest.raises(caustic.Cancelled):
        caustic.tolerance(design_dir, tmp_path / "r", cancel=lambda: True, **SMALL)
    assert not (tmp_path / "r").exists()  # writes nothing, not even the folder
    with pytest.raises(caustic.InputError) as e:
        caustic.tolerance(design_dir, trials=-1)
    assert e.value.pointer == "trials"


def test_a_report_folder_is_made_with_its_missing_parents(design_dir, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    report = caustic.tolerance(design_dir, "out/tolerance", **SMALL)
    assert report == json.loads((tmp_path / "out/tolerance/report.json").read_text())


def test_a_cancelled_study_leaves_no_new_parent_folders(design_dir, tmp_path):
    with pytest.raises(caustic.Cancelled):
        caustic.tolerance(design_dir, tmp_path / "new/report", cancel=lambda: True, **SMALL)
    assert not (tmp_path / "new").exists()
