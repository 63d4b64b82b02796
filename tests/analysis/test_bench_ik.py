"""The IK benchmark runs end to end on a handful of targets (the full run is `calfarm bench ik`)."""

import json

import pytest
from conftest import load_analysis

from calfarm_kin.cli import main

ik_benchmark = load_analysis("bench_ik")


def _bench():
    return ik_benchmark


def test_tiny_benchmark_with_peers(tmp_path):
    bench = _bench()
    lines = []
    res = bench.run(n_reach=6, n_unreach=2, seed=3, peers=True, log=lines.append)
    solvers = res["solvers"]
    for name in ("DLS reach", "DLS track (warm)", "QP (proxqp)", "analytic", "DLS batch"):
        assert name in solvers
        assert solvers[name]["reachable"]["success_rate"] == 1.0
        assert solvers[name]["reachable"]["limit_violations"] == 0
    for name in ("DLS reach", "QP (proxqp)"):
        assert solvers[name]["unreachable"]["success_rate"] == 0.0
        assert solvers[name]["unreachable"]["gap_to_true_distance_max_m"] < 1e-3
    peers = [n for n in solvers if n.split()[0] in ("pink", "placo", "mink", "ikpy")]
    skipped = [line for line in lines if "skipped" in line]
    assert len(peers) + len(skipped) >= 5  # every peer either ran or said why not
    md = bench.to_markdown(res)
    assert "| DLS reach |" in md and "| ratio |" in md
    json.dumps(res)


def test_cli_bench_ik_writes_markdown_and_json(tmp_path, capsys):
    assert (
        main(
            [
                "bench",
                "ik",
                "--reachable",
                "3",
                "--unreachable",
                "1",
                "--no-peers",
                "--out",
                str(tmp_path),
            ]
        )
        == 0
    )
    data = json.loads((tmp_path / "ik_benchmark.json").read_text())
    assert data["n_reachable"] == 3 and "DLS batch" in data["solvers"]
    assert (tmp_path / "ik_benchmark.md").read_text().startswith("# Position-IK benchmark")
    assert "ik_benchmark.md" in capsys.readouterr().out


def test_cli_bench_ik_rejects_bad_counts(tmp_path, capsys):
    assert main(["bench", "ik", "--reachable", "0", "--out", str(tmp_path)]) == 2
    assert "at least 1" in capsys.readouterr().err


@pytest.mark.parametrize("peer", ["pink", "placo", "mink", "ikpy"])
def test_each_peer_solves_a_reachable_target(robot, q_stand, peer):
    pytest.importorskip({"pink": "pink", "placo": "placo", "mink": "mink", "ikpy": "ikpy"}[peer])
    import numpy as np

    from calfarm_kin.kinematics import arm_chain

    bench = _bench()
    chain = arm_chain(robot, "left", q_stand)
    a = np.array([0.05, -0.7, 0.4])
    target = chain.fk(a)[0]
    make = {
        "pink": lambda: bench.PinkPeer(robot, "left", q_stand, "proxqp"),
        "placo": lambda: bench.PlacoPeer(robot, "left", q_stand),
        "mink": lambda: bench.MinkPeer(robot, "left", q_stand, "proxqp"),
        "ikpy": lambda: bench.IkpyPeer(robot, "left", q_stand),
    }[peer]
    out = make().solve(target, a + 0.05)
    assert np.linalg.norm(chain.fk(out)[0] - target) < 1e-3


def test_missing_peers_are_skipped_with_a_message(robot, q_stand, monkeypatch):
    import sys

    bench = _bench()
    for mod in ("pink", "mink", "ikpy", "ikpy.chain"):
        monkeypatch.setitem(sys.modules, mod, None)  # import now raises ImportError
    lines = []
    peers, _ = bench.build_peers(robot, "left", q_stand, log=lines.append)
    names = [p.name for p in peers]
    assert names == ["placo", "placo (warm)"]
    for mod in ("pink", "mink", "ikpy"):
        assert any(f"peer {mod} skipped: not installed" in line for line in lines)
