"""A Ray cluster on this machine, bound to 127.0.0.1, started the way a user would (`ray start`).

For trying `--address` without a real cluster, and for the tests. Each node is one
`ray start --block` process in its own session, so the cluster is stopped by ending exactly the
processes it started (never `ray stop`, which ends every Ray process on the machine, other
users' included). Equivalent shell commands (token auth is on by default in Ray >= 2.5x):

    export RAY_AUTH_TOKEN_PATH=$PWD/ray_token
    python -c "import secrets; print(secrets.token_hex(32))" > ray_token
    RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0 ray start --head --node-ip-address 127.0.0.1 \\
        --port 6380 --num-cpus 1 --include-dashboard false --disable-usage-stats
    ray start --address "$(hostname):6380" --num-cpus 1 --disable-usage-stats  # a worker node

Ray (2.61) rewrites the loopback names (127.0.0.1, localhost) in `--node-ip-address` and
`--address` to the machine's outward IP, and then listens on every interface, unless
RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0, which it allows for the head and drivers but not for a
worker node. A worker node therefore reaches the head through another name of 127.0.0.1 (here
`hostname`, see `loopback_alias`); it then takes 127.0.0.1 as its own address from the route.
"""

from __future__ import annotations

import os
import secrets
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from calfarm_kin.errors import CalfarmError

__all__ = ["LocalRayCluster", "ray_executable", "free_port", "loopback_alias"]

_OBJECT_STORE_BYTES = 256 * 2**20  # per node; campaign records are small
_LOOPBACK_NAMES = {"localhost", "127.0.0.1", "::1", "localhost.localdomain"}


def loopback_alias() -> str:
    """A host name other than 'localhost' that resolves to 127.0.0.1 (this machine's name, or an
    alias of 127.0.0.1 in /etc/hosts); CalfarmError when there is none."""
    names = [socket.gethostname()]
    try:
        host, aliases, _ = socket.gethostbyaddr("127.0.0.1")
        names += [host, *aliases]
    except OSError:
        pass
    for name in names:
        if name and name not in _LOOPBACK_NAMES:
            try:
                if socket.gethostbyname(name) == "127.0.0.1":
                    return name
            except OSError:
                continue
    raise CalfarmError(
        "a Ray worker node on 127.0.0.1 needs a host name other than localhost "
        "that resolves to 127.0.0.1 (Ray rewrites 127.0.0.1 and localhost to the "
        "outward IP); add one to /etc/hosts, e.g. '127.0.0.1 calfarm-loopback'"
    )


def ray_executable() -> str:
    """The `ray` command next to this Python (the venv's), else the one on PATH."""
    import sys

    here = Path(sys.executable).with_name("ray")
    found = str(here) if here.is_file() else shutil.which("ray")
    if not found:
        raise CalfarmError("the `ray` command is not installed: pip install 'ray>=2.61,<3'")
    return found


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class _Node:
    proc: subprocess.Popen
    log: Path
    procs: dict = field(default_factory=dict)  # pid -> psutil.Process seen so far


@dataclass
class LocalRayCluster:
    """Head (and worker nodes) on 127.0.0.1; `address` is what `--address` takes."""

    head_cpus: int = 1
    root: Path | None = None
    port: int = 0
    nodes: list[_Node] = field(default_factory=list)

    def __post_init__(self) -> None:
        self._own_root = self.root is None
        self.root = (
            Path(tempfile.mkdtemp(prefix="calfarm-ray-")) if self.root is None else Path(self.root)
        )
        self.root.mkdir(parents=True, exist_ok=True)
        self.token_path = self.root / "auth_token"
        if not self.token_path.is_file():
            self.token_path.write_text(secrets.token_hex(32))
            self.token_path.chmod(0o600)
        self.port = self.port or free_port()

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.port}"

    def env(self) -> dict[str, str]:
        """Environment for a driver (or `calfarm ... --address`) connecting to this cluster."""
        env = dict(
            os.environ, RAY_AUTH_TOKEN_PATH=str(self.token_path), RAY_USAGE_STATS_ENABLED="0"
        )
        env.pop("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", None)
        return env

    def _start(self, args: list[str], env: dict, name: str) -> _Node:
        log = self.root / f"{name}.log"
        with open(log, "w") as fh:
            proc = subprocess.Popen(
                [ray_executable(), "start", "--block", *args],
                env=env,
                stdout=fh,
                stderr=subprocess.STDOUT,
                start_new_session=True,
            )
        node = _Node(proc, log)
        self.nodes.append(node)
        return node

    def start(self, timeout_s: float = 60.0) -> LocalRayCluster:
        """Start the head and wait until its GCS port accepts connections."""
        env = dict(self.env(), RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0")
        self._start(
            [
                "--head",
                "--node-ip-address",
                "127.0.0.1",
                "--port",
                str(self.port),
                "--num-cpus",
                str(self.head_cpus),
                "--include-dashboard",
                "false",
                "--object-store-memory",
                str(_OBJECT_STORE_BYTES),
                "--temp-dir",
                str(self.root / "ray"),
                "--disable-usage-stats",
            ],
            env,
            "head",
        )
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.nodes[0].proc.poll() is not None:
                raise CalfarmError(f"ray head exited: {self.nodes[0].log.read_text()[-2000:]}")
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", self.port)) == 0:
                    return self
            time.sleep(0.25)
        raise CalfarmError(f"ray head did not listen on {self.address} within {timeout_s} s")

    def add_worker(self, num_cpus: int = 1) -> _Node:
        """Start one worker node joining the head (returns once its process is up)."""
        head = f"{loopback_alias()}:{self.port}"
        return self._start(
            [
                "--address",
                head,
                "--num-cpus",
                str(num_cpus),
                "--object-store-memory",
                str(_OBJECT_STORE_BYTES),
                "--temp-dir",
                str(self.root / "ray"),
                "--disable-usage-stats",
            ],
            self.env(),
            f"worker{len(self.nodes)}",
        )

    def alive_nodes(self) -> int:
        """Nodes the head counts as active (`ray status`), 0 while it cannot tell."""
        env = dict(self.env(), RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER="0")
        try:
            out = subprocess.run(
                [ray_executable(), "status", "--address", self.address],
                env=env,
                capture_output=True,
                text=True,
                timeout=30,
            ).stdout
        except subprocess.TimeoutExpired:
            return 0
        active = out.split("Active:", 1)[-1].split("Pending:", 1)[0] if "Active:" in out else ""
        return sum(line.strip().startswith("1 node_") for line in active.splitlines())

    def wait_for_nodes(self, n: int, timeout_s: float = 90.0) -> None:
        """Return once n nodes are active; CalfarmError naming the logs otherwise."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.alive_nodes() >= n:
                return
            time.sleep(0.5)
        logs = "\n".join(node.log.read_text()[-800:] for node in self.nodes)
        raise CalfarmError(
            f"the Ray cluster at {self.address} did not reach {n} nodes in {timeout_s} s:\n{logs}"
        )

    def node_processes(self, node: _Node) -> list:
        """The node's live processes (its `ray start`, raylet, agents and task workers)."""
        import psutil

        try:
            root = psutil.Process(node.proc.pid)
            procs = [root] + root.children(recursive=True)
        except psutil.NoSuchProcess:
            procs = []
        for p in procs:
            node.procs.setdefault(p.pid, p)
        return procs

    def kill_node(self, node: _Node) -> None:
        """SIGKILL a node and every process it started, as a machine that dies would."""
        for p in self.node_processes(node):
            _kill(p)
        node.proc.wait(timeout=10)

    def stop(self, grace_s: float = 10.0) -> None:
        """End the processes this cluster started: SIGTERM, then SIGKILL after grace_s."""
        for node in reversed(self.nodes):
            self.node_processes(node)
            if node.proc.poll() is None:
                node.proc.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + grace_s
        for node in self.nodes:
            try:
                node.proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        for node in self.nodes:
            for p in node.procs.values():
                _kill(p)
            if node.proc.poll() is None:
                node.proc.wait(timeout=10)
        self.nodes.clear()
        if self._own_root:
            shutil.rmtree(self.root, ignore_errors=True)

    def __enter__(self) -> LocalRayCluster:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _kill(proc) -> None:
    """SIGKILL a psutil.Process unless it is gone (psutil refuses a pid reused since)."""
    import psutil

    try:
        proc.kill()
    except (psutil.NoSuchProcess, psutil.AccessDenied):
        pass
