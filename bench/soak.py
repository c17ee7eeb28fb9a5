"""Soak: many full-pipeline episodes on the embedded simulator (UASTestEnv, the real model gateway, the Random
agent, the results written to a run directory, as ``aitester random`` runs them), sampling the resident memory,
open files and threads of every process taking part: this Python process, the gateway JVM and the simulator.
After the warm-up it reports each process's growth, and after the run the processes and ports left behind.

    nice -n 10 .venv/bin/python bench/soak.py [--episodes 1000] [--warmup 50] [--every 10] [--seed 1] [--faults A,B]

Targets: RSS growth <= 10 % after warm-up, no growth in open files or threads, nothing left after the run.
The last line is the headline ``rss_growth_pct=<largest over the processes> fd_growth=<n> thread_growth=<n>
left_processes=<n> left_ports=<n>``.
"""

from __future__ import annotations

import argparse
import socket
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import psutil

from aitester.agents.random_agent import RandomAgent
from aitester.config import RunConfig, gateway_constraints, system_files
from aitester.env import UASTestEnv
from aitester.experiment import DEFAULT_FAULTS
from aitester.gateway import ModelGateway
from aitester.recording import RunRecorder
from aitester.results import RunWriter
from aitester.train import run_episode, run_record


@dataclass(frozen=True)
class Usage:
    """One process's resources at one moment."""

    rss: int
    fds: int
    threads: int

    @classmethod
    def of(cls, process: psutil.Process) -> Usage:
        with process.oneshot():
            return cls(process.memory_info().rss, process.num_fds(), process.num_threads())


def growth(first: Usage, last: Usage) -> tuple[float, int, int]:
    """(RSS growth in %, open-file growth, thread growth) from ``first`` to ``last``."""
    return 100.0 * (last.rss - first.rss) / first.rss, last.fds - first.fds, last.threads - first.threads


def port_listening(port: int) -> bool:
    """Whether something still accepts connections on 127.0.0.1:``port``."""
    with socket.socket() as s:
        s.settimeout(1.0)
        return s.connect_ex(("127.0.0.1", port)) == 0


def simulator_port(env: UASTestEnv) -> int:
    return int(env._link._simulator.connection_string.rsplit(":", 1)[1])


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=1000, help="episodes in all, warm-up included (default 1000)")
    p.add_argument("--warmup", type=int, help="episodes before the baseline sample (default 5 %% of --episodes, "
                                              "at least 1)")
    p.add_argument("--every", type=int, default=10, help="episodes between two samples (default 10)")
    p.add_argument("--steps", type=int, default=60, help="max_episode_steps (DESIGN.md default 60)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--faults", default=",".join(DEFAULT_FAULTS))
    args = p.parse_args()
    warmup = args.warmup if args.warmup is not None else max(1, args.episodes // 20)
    if not 0 < warmup < args.episodes or args.every < 1:
        p.error(f"need 0 < --warmup ({warmup}) < --episodes ({args.episodes}) and --every >= 1")
    faults = tuple(f for f in args.faults.split(",") if f)
    model, constraints = system_files("ArduCopter")
    print(f"config: system=ArduCopter vehicle=embedded(lockstep) agent=random episodes={args.episodes} "
          f"warmup={warmup} every={args.every} max_episode_steps={args.steps} seed={args.seed} "
          f"faults={list(faults)}", flush=True)
    me = psutil.Process()
    children_before = {c.pid for c in me.children(recursive=True)}
    baseline: dict[str, Usage] = {}
    latest: dict[str, Usage] = {}
    peak_rss: dict[str, int] = {}
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory() as tmp:
        gateway = ModelGateway(model=str(model), constraints=gateway_constraints(constraints))
        env = UASTestEnv(model, constraints, gateway=gateway, seed=args.seed, faults=faults,
                         max_episode_steps=args.steps)
        ports = {"gateway": gateway.port, "simulator": simulator_port(env)}
        try:
            agent = RandomAgent(env.observation_space, env.action_space, seed=args.seed)
            cfg = RunConfig(run_dir=Path(tmp), phase="random", agent="random", episodes=args.episodes,
                            seed=args.seed, faults=faults, max_episode_steps=args.steps, tensorboard=False,
                            progress=False)
            writer = RunWriter(Path(tmp), run_record(cfg, env, agent.hyperparameters()))
            recorder = RunRecorder(env, writer, seed=args.seed)
            restarts = 0
            for episode in range(args.episodes):
                run_episode(recorder, agent, episode, learn=False)
                done = episode + 1
                if done % args.every and done not in (warmup, args.episodes):
                    continue
                simulator = env._link._simulator  # the EmbeddedVehicle the environment (re)started
                processes = {"python": me, "gateway": psutil.Process(gateway.pid),
                             "simulator": psutil.Process(simulator.process.pid)}
                restarts = gateway.restarts
                ports["simulator"] = simulator_port(env)
                latest = {name: Usage.of(proc) for name, proc in processes.items()}
                for name, usage in latest.items():
                    peak_rss[name] = max(peak_rss.get(name, 0), usage.rss)
                if done == warmup:
                    baseline = dict(latest)
                print(f"episode {done:5d} t={time.monotonic() - t0:7.0f}s "
                      + " ".join(f"{n}: rss={u.rss / 2**20:.1f}MiB fds={u.fds} threads={u.threads}"
                                 for n, u in latest.items()), flush=True)
            writer.close()
        finally:
            env.close()
            gateway.close()
    wall = time.monotonic() - t0
    # Give exiting children a moment: close() waits for the JVM, the simulator's stop waits for its exit.
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and {c.pid for c in me.children(recursive=True)} - children_before:
        time.sleep(0.2)
    left_processes = [c for c in me.children(recursive=True) if c.pid not in children_before]
    left_ports = [f"{name}:{port}" for name, port in ports.items() if port_listening(port)]
    print(f"wall={wall:.0f}s episodes={args.episodes} episodes_per_hour={args.episodes / wall * 3600:.0f} "
          f"gateway_restarts={restarts}")
    worst = {"rss": 0.0, "fds": 0, "threads": 0}
    for name in latest:
        rss, fds, threads = growth(baseline[name], latest[name])
        print(f"{name}: rss {baseline[name].rss / 2**20:.1f} -> {latest[name].rss / 2**20:.1f} MiB "
              f"({rss:+.1f} %, peak {peak_rss[name] / 2**20:.1f} MiB), fds {baseline[name].fds} -> "
              f"{latest[name].fds} ({fds:+d}), threads {baseline[name].threads} -> {latest[name].threads} "
              f"({threads:+d})")
        worst = {"rss": max(worst["rss"], rss), "fds": max(worst["fds"], fds),
                 "threads": max(worst["threads"], threads)}
    print(f"left after the run: processes {[f'{c.pid} {c.name()}' for c in left_processes] or 'none'}, "
          f"ports {left_ports or 'none'}")
    print(f"rss_growth_pct={worst['rss']:.1f} fd_growth={worst['fds']} thread_growth={worst['threads']} "
          f"left_processes={len(left_processes)} left_ports={len(left_ports)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
