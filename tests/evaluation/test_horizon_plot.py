import json
import struct
import subprocess
import sys
from pathlib import Path

import pytest

from p2p_tamp.evaluation.horizon_plot import plot_horizons, read_report


def _report(slope: float) -> dict[str, object]:
    """A multi-step report in the shape evaluate_horizons returns."""
    rows = {
        strategy: [
            {
                "h": h,
                "position_error_cm_median": scale * slope * (h - 1),
                "position_error_cm_mean": scale * slope * h,
                "f1_spatial_feasibility": 0.95 - 0.01 * scale * h,
                "f1_spatial": 0.96,
                "f1_feasibility": 0.8,
            }
            for h in range(1, 5)
        ]
        for strategy, scale in (("hybrid", 1.0), ("latent", 4.0))
    }
    return {"multi_step": {"data/traj4": {"trajectories": 3, "horizon": 4, **rows}}}


def _png_size(path: Path) -> tuple[int, int]:
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", header[16:24])
    return width, height


def test_plot_from_checkpoint_directories(tmp_path: Path) -> None:
    for name, slope in (("delta", 0.1), ("absolute", 0.5)):
        (tmp_path / name).mkdir()
        (tmp_path / name / "eval.json").write_text(json.dumps(_report(slope)))
    reports = dict(read_report(tmp_path / name) for name in ("delta", "absolute"))
    assert list(reports) == ["delta", "absolute"]
    assert reports["absolute"]["latent"][3]["position_error_cm_median"] == pytest.approx(6.0)
    out = plot_horizons(reports, tmp_path / "pictures" / "horizons.png")
    assert _png_size(out) == (1100, 420)


def test_a_report_without_horizons_is_refused_naming_the_file(tmp_path: Path) -> None:
    single_only = tmp_path / "single.json"
    single_only.write_text(json.dumps({"single_step": {}, "multi_step": {}}))
    with pytest.raises(ValueError, match=r"single\.json: no multi-step evaluation"):
        read_report(single_only)
    not_json = tmp_path / "notes.json"
    not_json.write_text("not json")
    with pytest.raises(ValueError, match=r"notes\.json: not a JSON eval-model report"):
        read_report(not_json)


def test_cli_plot_horizons_json_and_duplicate_labels(tmp_path: Path) -> None:
    for parent in ("a", "b"):
        (tmp_path / parent / "delta").mkdir(parents=True)
        (tmp_path / parent / "delta" / "eval.json").write_text(json.dumps(_report(0.2)))
    run = [sys.executable, "-m", "p2p_tamp", "plot-horizons"]
    out = tmp_path / "h.png"
    ok = subprocess.run(
        [*run, str(tmp_path / "a" / "delta"), "--out", str(out), "--json"],
        capture_output=True,
        text=True,
    )
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout) == {"status": "ok", "picture": str(out), "models": ["delta"]}
    assert out.stat().st_size > 0
    same = subprocess.run(
        [*run, str(tmp_path / "a" / "delta"), str(tmp_path / "b" / "delta"), "--out", str(out)],
        capture_output=True,
        text=True,
    )
    assert same.returncode == 2
    assert (
        "share a label" in same.stderr and "delta" in same.stderr and "Traceback" not in same.stderr
    )
