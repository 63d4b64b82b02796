"""A real Ray cluster on 127.0.0.1 (head + one worker node, started with `ray start`): a campaign
through --address matches the serial one, and a worker node killed mid-campaign loses nothing."""

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("ray")
psutil = pytest.importorskip("psutil")

from calfarm_kin.campaign import run_campaign  # noqa: E402
from calfarm_kin.campaign.cluster import LocalRayCluster, loopback_alias  # noqa: E402
from calfarm_kin.campaign.sweep import parse_param, sweep_jobs  # noqa: E402
from calfarm_kin.errors import CalfarmError  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PARAM = "yaw_to_pinch_reach_m=0.13:0.17:16"
N_JOBS = 16
SAMPLES = 1500


def _listening(procs):
    out = []
    for p in procs:
        try:
            out += [
                c.laddr for c in p.net_connections(kind="inet") if c.status == psutil.CONN_LISTEN
            ]
        except psutil.NoSuchProcess:
            pass
    return out


def _running_a_job(cluster, node) -> bool:
    names = []
    for p in cluster.node_processes(node):
        try:
            names.append(p.name())
        except psutil.NoSuchProcess:
            pass
    return "ray::_execute" in names


@pytest.mark.slow
def test_cluster_campaign_survives_a_killed_worker_node(tmp_path):
    try:
        loopback_alias()
    except CalfarmError as exc:  # the worker node could not join on 127.0.0.1
        pytest.skip(str(exc))
    cluster = LocalRayCluster(head_cpus=1)  # under /tmp: Ray's socket paths must be short
    try:
        cluster.start()
        worker = cluster.add_worker(num_cpus=1)
        cluster.wait_for_nodes(2)
        out = tmp_path / "out"
        env = dict(cluster.env(), PYTHONPATH=str(ROOT))
        proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "calfarm_kin.cli",
                "sweep",
                "--param",
                PARAM,
                "--samples",
                str(SAMPLES),
                "--address",
                cluster.address,
                "--out",
                str(out),
            ],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        )
        results = out / "results.jsonl"

        def lines():
            if not results.is_file():
                return []
            return [json.loads(x) for x in results.read_text().splitlines() if x.strip()]

        # kill the worker node while it runs a job, after it has finished at least one
        worker_pids, deadline, killed_at = set(), time.monotonic() + 180, None
        while time.monotonic() < deadline and proc.poll() is None:
            worker_pids |= {p.pid for p in cluster.node_processes(worker)}
            done_on_worker = [r for r in lines() if r["pid"] in worker_pids]
            if done_on_worker and _running_a_job(cluster, worker):
                listening = _listening(
                    cluster.node_processes(worker) + cluster.node_processes(cluster.nodes[0])
                )
                cluster.kill_node(worker)
                killed_at = len(lines())
                break
            time.sleep(0.02)
        if killed_at is None:
            proc.kill()
            log, _ = proc.communicate(timeout=60)
            pytest.fail(
                f"the worker node never ran a job while others were left: {lines()} "
                f"{log[-2000:]} {worker.log.read_text()[-2000:]}"
            )
        assert listening and all(a.ip in ("127.0.0.1", "::ffff:127.0.0.1") for a in listening), (
            listening
        )
        log, _ = proc.communicate(timeout=300)
        assert proc.returncode == 0, log[-3000:]
        recs = lines()
        assert killed_at < len(recs), log[-2000:]  # the campaign went on after the kill
        keys = [r["key"] for r in recs]
        assert sorted(keys) == [f"variant-{i:04d}" for i in range(N_JOBS)], keys  # none lost/twice
        assert all(r["ok"] for r in recs), [r["error"] for r in recs if not r["ok"]]
        # the job running on the killed node was retried on the head
        late = [r for r in recs[killed_at:] if r["pid"] not in worker_pids]
        assert late, (killed_at, recs, worker_pids)
        summary = json.loads((out / "summary.json").read_text())
        assert (summary["jobs"], summary["failed"], summary["workers"]) == (N_JOBS, 0, 2), summary
        assert summary["address"] == cluster.address
    finally:
        procs = [p for n in cluster.nodes for p in n.procs.values()]
        cluster.stop()
    assert not [p for p in procs if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]

    # the same jobs serially in this process give the same numbers
    serial = run_campaign(sweep_jobs([parse_param(PARAM)], samples=SAMPLES), progress=False)
    by_key = {r["key"]: r["result"] for r in recs}
    assert by_key == serial.results()
