"""Monte Carlo seeds on a Dask distributed cluster: ``uvms run --seeds N --cluster ADDRESS``.

``--cluster local`` starts an embedded ``distributed.LocalCluster`` of ``--jobs`` worker
processes (one thread each) that listens on 127.0.0.1 only (scheduler, workers, nannies and the
scheduler's HTTP port, a free one): nothing is reachable from another machine.
``--cluster tcp://HOST:PORT`` connects to a scheduler started with ``dask scheduler``, whose
workers (``dask worker tcp://HOST:PORT``) may be on other machines; ``--jobs`` is then not used,
the workers' threads decide how many seeds run at once.

Each seed is one task, :func:`seed_task`: monte_carlo.execute_seed on the worker, the graph or the
library loop, into ``<out>/seed_<s>/`` (the worker writes there itself: ``--out`` must be the
same folder on every worker's machine, a shared file system; :func:`run_on_cluster` checks that
each worker sees it before any seed is sent). The task's result is the seed's RunOutcome (metrics
or error); the client prints the same per-seed lines and progress line as the local run
(monte_carlo.MonteCarloProgress), from the ``started`` and ``step`` events the tasks log on the
scheduler (Worker.log_event, Client.subscribe_topic). A task that raises, or a worker that dies
under it (KilledWorker), fails that seed only. Ctrl-C: the seeds not started are cancelled, then
each worker is told (Client.run), its running seeds see it with their next progress report (the
library loop once a simulated second, a graph once it steps: one still starting up starts
first), and they stop as they do locally (the graph stops its nodes in
order); the summary of the finished ones is written.

A graph per seed on a cluster: each seed's graph takes a ROS domain with
uvms_bringup.domains.DomainLease on the worker's machine, a lock file in that machine's temporary
folder, so the workers of one machine never share a domain, and the ``host`` network (the only
one allowed with --cluster) keeps each machine's DDS traffic on that machine, so the same domain
id leased on two machines is two separate graphs. With ``--network external`` the leases of two
machines would not know of each other and two graphs could meet on one domain: refused.
"""

from __future__ import annotations

import os
import socket
import threading
import time
import uuid
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any, Final

from uvms_bringup import isolation
from uvms_bringup.monte_carlo import (
    MonteCarloProgress,
    execute_seed,
    seed_failed,
    seed_report,
)
from uvms_bringup.runner import RunOutcome, RunSpec

if TYPE_CHECKING:
    from distributed import Client, Future

LOCAL: Final = "local"
LOOPBACK: Final = "127.0.0.1"
CONNECT_TIMEOUT_S: Final = 30.0  # to reach the scheduler, and for its first worker
STEP_EVENT_PERIOD_S: Final = 1.0  # a running seed logs its simulated time at most this often
STOP_GRACE_S: Final = 90.0  # after Ctrl-C, how long the running seeds may take to stop
POLL_S: Final = 0.25  # the client looks at its futures and the stop request this often


class ClusterError(RuntimeError):
    """The cluster cannot run the campaign; the text is the whole message for the user."""


def check_address(address: str) -> None:
    """``local`` or ``tcp://HOST:PORT``; ClusterError otherwise."""
    if address == LOCAL:
        return
    host, _, port = address.removeprefix("tcp://").rpartition(":")
    if not address.startswith("tcp://") or not host or not port.isdigit():
        raise ClusterError(f"expected {LOCAL} or tcp://HOST:PORT, got {address!r}")


def check_network(via: str, network: str) -> None:
    """ClusterError for a graph per seed on another network than ``host`` (see the module)."""
    if via == "graph" and network != isolation.HOST:
        raise ClusterError(
            f"--network {network}: a graph per seed on a cluster needs --network host (each "
            "machine's domain leases keep its own graphs apart, not another machine's)"
        )


@contextmanager
def connect(address: str, workers: int) -> Iterator[Client]:
    """A Client of the embedded LocalCluster (``local``, on 127.0.0.1) or of a scheduler."""
    check_address(address)
    from distributed import Client, LocalCluster

    if address == LOCAL:
        with (
            LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                host=LOOPBACK,
                scheduler_port=0,
                dashboard_address=f"{LOOPBACK}:0",
                worker_dashboard_address=f"{LOOPBACK}:0",
                preload=[__name__],  # dask_setup below
            ) as local,
            Client(local) as client,
        ):
            yield client
        return
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as error:
        raise ClusterError(f"cannot reach the scheduler: {error}") from None
    with client:
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except TimeoutError:
            raise ClusterError(
                f"no worker joined the scheduler within {CONNECT_TIMEOUT_S:.0f} s (start one "
                f"with `dask worker {address}`)"
            ) from None
        yield client


def dask_setup(worker: object) -> None:
    """Preload of the embedded LocalCluster's worker processes: a process group of their own,
    so that the terminal's Ctrl-C reaches the client only, which stops the seeds in order (the
    nodes of a graph have sessions of their own already, uvms_bringup.processes)."""
    os.setpgrp()


def _worker_sees(folder: str) -> tuple[str, bool]:
    """(host name, whether ``folder`` is a folder here): run on each worker."""
    return socket.gethostname(), Path(folder).is_dir()


def check_workers(client: Client, folder: Path) -> None:
    """ClusterError naming the workers that do not see ``folder`` (not a shared file system)."""
    blind = [
        f"{address} on {host}"
        for address, (host, seen) in client.run(_worker_sees, str(folder)).items()
        if not seen
    ]
    if blind:
        raise ClusterError(
            f"{len(blind)} worker(s) do not see {folder} ({', '.join(blind)}): --out must be a "
            "folder the workers reach at the same path"
        )


_STOPPED: set[str] = set()  # the campaigns asked to stop, in this worker process


def _request_stop(campaign: str) -> None:
    """Run on each worker (Client.run) after Ctrl-C: the campaign's running seeds stop."""
    _STOPPED.add(campaign)


def seed_task(seed: int, spec: RunSpec, via: str, network: str, campaign: str) -> RunOutcome:
    """One seed on a worker: monte_carlo.execute_seed, its events logged, stop on request."""
    from distributed import get_worker

    worker = get_worker()
    os.environ[isolation.NETWORK_VARIABLE] = network  # graph_environment reads it
    stop = threading.Event()
    last = 0.0

    def step(_case: str, t: float, duration: float, _rtf: float | None) -> None:
        nonlocal last
        if campaign in _STOPPED:
            stop.set()
        now = time.monotonic()
        if now - last >= STEP_EVENT_PERIOD_S or t >= duration:
            last = now
            worker.log_event(_topic(campaign), {"seed": seed, "t": t, "duration": duration})

    worker.log_event(_topic(campaign), {"seed": seed, "started": True})
    return execute_seed(spec, via, stop, step)


def _topic(campaign: str) -> str:
    return f"uvms-mc-{campaign}"


def run_on_cluster(
    address: str,
    workers: int,
    specs: Mapping[int, RunSpec],
    via: str,
    stop: threading.Event,
    progress: MonteCarloProgress,
) -> dict[int, RunOutcome | None]:
    """The seeds as tasks on the cluster at ``address``; None for a seed that never started."""
    folder = next(iter(specs.values())).scenario_path.parent
    network = isolation.network_of(os.environ)
    check_network(via, network)
    outcomes: dict[int, RunOutcome | None] = dict.fromkeys(specs)
    with connect(address, workers) as client:
        check_workers(client, folder)
        campaign = uuid.uuid4().hex[:12]
        ended: set[int] = set()
        started: set[int] = set()
        lock = threading.Lock()

        def on_event(event: tuple[float, Any]) -> None:
            message = event[1]
            seed = message["seed"]
            with lock:
                if seed in ended:
                    return
                if message.get("started"):
                    started.add(seed)
                    progress.started(seed)
                else:
                    progress.step(seed, message["t"], message["duration"])

        client.subscribe_topic(_topic(campaign), on_event)
        futures: dict[Future, int] = {
            client.submit(
                seed_task,
                seed,
                spec,
                via,
                network,
                campaign,
                key=f"uvms-seed-{seed}-{campaign}",
                pure=False,
            ): seed
            for seed, spec in specs.items()
        }
        pending = set(futures)
        stopping = False
        deadline = float("inf")
        while pending:
            if stop.is_set() and not stopping:
                # Cancel first: a running seed that stops cannot let a waiting one start.
                stopping, deadline = True, time.monotonic() + STOP_GRACE_S
                with lock:
                    waiting = [f for f in pending if futures[f] not in started]
                client.cancel(waiting)
                pending -= set(waiting)
                client.run(_request_stop, campaign)
            if time.monotonic() > deadline:  # e.g. its worker was lost: not waited for
                client.cancel(list(pending))
                for future in pending:
                    seed = futures[future]
                    outcomes[seed] = RunOutcome(
                        specs[seed].case,
                        specs[seed].run_dir,
                        error=f"did not stop within {STOP_GRACE_S:.0f} s of the interrupt",
                        interrupted=True,
                    )
                    with lock:
                        ended.add(seed)
                        progress.ended(seed, False, seed_report(seed, outcomes[seed]))
                break
            for future in [f for f in pending if f.done()]:
                pending.discard(future)
                seed = futures[future]
                outcome = _outcome(future, specs[seed], stopping)
                with lock:
                    ended.add(seed)
                    progress.ended(seed, seed_failed(outcome), seed_report(seed, outcome))
                outcomes[seed] = outcome
            time.sleep(POLL_S)
        client.unsubscribe_topic(_topic(campaign))
    return outcomes


def _outcome(future: Future, spec: RunSpec, stopping: bool) -> RunOutcome:
    """The task's RunOutcome, or the error of a task that raised or whose worker died."""
    if future.status == "finished":
        return future.result()
    if future.status == "cancelled":
        text = "on the cluster: cancelled"
    else:
        error = future.exception()
        text = f"on the cluster: {type(error).__name__}: {error}"
    return RunOutcome(spec.case, spec.run_dir, error=text, interrupted=stopping)
