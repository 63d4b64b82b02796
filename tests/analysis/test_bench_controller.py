"""The walker's step-cost benchmark runs end to end on short walks (the full run: `make bench`)."""

import json

from conftest import load_analysis

bench = load_analysis("bench_controller")


def test_quick_benchmark_writes_percentiles_and_load(tmp_path, capsys):
    data = bench.main(["--quick", "--out", str(tmp_path)])
    assert set(data["runs"]) == {"vx 0.3 m/s", "random commands", "vx 0.2 m/s, 0.5 kg payload"}
    for row in data["runs"].values():
        s = row["step_ms"]
        assert not row["fell"] and s["ticks"] > 0
        assert 0 < s["p50"] <= s["p90"] <= s["p99"] <= s["max"]
    for name in bench.RTF_WALKS:  # the walk's real-time factor against bare physics beside it
        rtf = data["runs"][name]["rtf"]
        assert rtf["bare_physics_rtf"] > 0 and len(rtf["bare_physics_rtf_each"]) == 2
        assert 0 < rtf["ratio"] == rtf["ratio_median"]
    doc = json.loads((tmp_path / "controller_cost.json").read_text())
    assert "load_avg_1min" in doc and doc["headline"][0]["unit"] == "ms"
    md = (tmp_path / "controller_cost.md").read_text()
    assert md.startswith("# Walking controller step cost") and "| all |" in md
    assert "| vx 0.3 m/s | " in md.split("bare physics RTF")[1]
    assert "p50" in capsys.readouterr().out
