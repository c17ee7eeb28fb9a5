"""The ``aitester`` command.

    aitester experiment                 the ArduCopter experiment on the embedded simulator (about 15 minutes)
    aitester experiment --full          the paper's budget: 1000 training and 100 evaluation episodes
    aitester train   [--agent NAME]     train an agent (default: the paper's DQN+LSTM)
    aitester eval    --load MODEL.zip   fly a trained model without learning
    aitester random                     the Random baseline
    aitester report  RUN_DIR            report of an experiment or of one run
    aitester replay  RUN_DIR EPISODE    re-fly one test path and re-check its constraints
    aitester export  RUN_DIR EPISODE    turn one test path into an executable pytest file
    aitester fly --events E1,E2,... --csv OUT.csv   fly a scripted flight, write its samples for eval-log
    aitester eval-log --log F.tlog|F.bin|F.csv     check a recorded flight against the constraints offline

Without ``--connect`` or ``--sitl``, the embedded simulator is started and stopped at exit.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path

from aitester.config import (DEFAULT_SYSTEM, PAPER_EVAL_EPISODES, PAPER_TRAIN_EPISODES, REPO_ROOT, RunConfig,
                             system_files)
from aitester.policy import EVAL_POLICIES
from aitester.reward import DEFAULT_REWARD, REWARDS

RUNS = REPO_ROOT / "runs"


def _faults(text: str) -> tuple[str, ...]:
    """Fault names of any embedded vehicle (``_airframe_faults`` checks them against the one flown)."""
    if text.strip().lower() in ("", "none"):
        return ()
    from uav_sim.vehicles import VEHICLE_CLASSES
    names = tuple(n.strip().upper() for n in text.split(",") if n.strip())
    for n in names:
        errors = _fault_errors(n, VEHICLE_CLASSES)
        if len(errors) == len(VEHICLE_CLASSES):
            raise argparse.ArgumentTypeError("; ".join(f"{v}: {e}" for v, e in errors.items()))
    return names


def _fault_errors(name: str, airframes) -> dict[str, str]:
    from uav_sim.vehicles import fault_param
    errors = {}
    for airframe in airframes:
        try:
            fault_param(name, airframe)
        except ValueError as e:
            errors[airframe] = str(e)
    return errors


def _airframe_faults(faults: tuple[str, ...], airframe: str) -> tuple[str, ...]:
    for name in faults:
        error = _fault_errors(name, (airframe,)).get(airframe)
        if error:
            build_parser().error(f"--faults: {error} (of the {airframe})")
    return faults


def _seeds(text: str) -> tuple[int, ...]:
    try:
        seeds = tuple(k for part in text.split(",") if part.strip() for k in _seed_range(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seeds {text!r}: expected comma-separated integers or ranges "
                                         f"FIRST-LAST") from None
    if not seeds or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"--seeds {text!r}: expected distinct comma-separated integers")
    return seeds


def _seed_range(part: str) -> range:
    first, sep, last = part.strip().partition("-")
    return range(int(first), int(last) + 1) if sep else range(int(first), int(first) + 1)


def _benchmark_agents(text: str) -> tuple[str, ...]:
    from aitester.benchmark import BY_NAME
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in BY_NAME]
    if unknown or not names:
        raise argparse.ArgumentTypeError(f"--agents {text!r}: unknown {unknown}; the benchmark's agents are "
                                         f"{', '.join(BY_NAME)}")
    return names


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: expected a positive integer")
    return value


def _hyperparameter(text: str) -> tuple[str, object]:
    name, sep, value = text.partition("=")
    if not sep:
        raise argparse.ArgumentTypeError(f"--hp {text!r}: expected NAME=VALUE")
    try:
        return name, json.loads(value)
    except json.JSONDecodeError:
        return name, value


def _speedup(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--speedup {text!r}: expected a number") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"--speedup {text!r}: ArduPilot SITL needs a speed-up > 0")
    return value


def _where(p: argparse.ArgumentParser) -> None:
    """--connect or --sitl, and the simulator's --instance and SITL's --speedup."""
    from uav_commands.vehicles import SITL_DEFAULT_SPEEDUP
    where = p.add_mutually_exclusive_group()
    where.add_argument("--connect", metavar="CONNECTION", help="DroneKit connection string of a running vehicle")
    where.add_argument("--sitl", action="store_true", help="start ArduPilot SITL from $ARDUPILOT_SITL")
    p.add_argument("--instance", type=int, help="embedded-simulator or SITL instance (port 5760 + 10 * N; "
                                                "default: a free one)")
    p.add_argument("--speedup", type=_speedup,
                   help=f"SITL's speed-up, with --sitl only (default {SITL_DEFAULT_SPEEDUP:g}: the fastest at "
                        f"which the flight verbs' SITL tests pass on a 2-core machine)")


def _common(p: argparse.ArgumentParser, *, episodes: bool = True, learning: bool = True) -> None:
    model, constraints = system_files(DEFAULT_SYSTEM)
    p.add_argument("--seed", type=int, default=1, help="base seed of the run (default 1)")
    if episodes:
        p.add_argument("--episodes", type=int, help="episodes to fly")
    p.add_argument("--faults", type=_faults, help="comma-separated embedded-simulator faults, or 'none'")
    _where(p)
    p.add_argument("--model", type=Path, default=model, help=f"UML model (default {model.relative_to(REPO_ROOT)})")
    shown = " ".join(str(c.relative_to(REPO_ROOT)) for c in constraints)
    p.add_argument("--constraints", type=Path, nargs="+", action="extend", metavar="OCL",
                   help=f"OCL constraint files, evaluated together (several after one flag, or the flag repeated; "
                        f"default {shown})")
    p.add_argument("--window", type=float, default=3.0, help="vehicle seconds per action (default 3)")
    if not learning:
        return
    p.add_argument("--run-dir", type=Path, help="results directory (default under runs/)")
    p.add_argument("--resume", action="store_true", help="continue the run in --run-dir")
    p.add_argument("--max-episode-steps", type=int, default=60, help="step limit of an episode (default 60)")
    p.add_argument("--hp", type=_hyperparameter, action="append", default=[], metavar="NAME=VALUE",
                   help="agent hyperparameter, e.g. --hp batch_size=64 (repeatable)")
    p.add_argument("--checkpoint-every", type=int, default=10, help="episodes between checkpoints (default 10)")
    p.add_argument("--reward", choices=REWARDS, default=DEFAULT_REWARD,
                   help=f"what a step pays: paper (Eq. 1) or novelty (new violations and margin shaping, "
                        f"aitester/README.md; default {DEFAULT_REWARD})")
    p.add_argument("--eval-policy", choices=EVAL_POLICIES, default="epsilon",
                   help="how evaluation picks a trained agent's actions (default epsilon)")
    p.add_argument("--eval-epsilon", type=float, default=0.05,
                   help="random-action chance per evaluation step with --eval-policy epsilon (default 0.05)")
    p.add_argument("--eval-temperature", type=float, default=1.0,
                   help="softmax temperature over the action values with --eval-policy softmax (default 1)")
    p.add_argument("--no-tensorboard", action="store_true", help="do not write TensorBoard logs")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="aitester", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="log at INFO level, the autopilot's STATUSTEXTs included")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("train", help="train an agent")
    _common(p)
    p.add_argument("--agent", default="dqn-lstm", help="registered agent name or module:Class (default dqn-lstm)")
    p.add_argument("--full", action="store_true", help=f"the paper's {PAPER_TRAIN_EPISODES} episodes")
    p.add_argument("--num-envs", type=int, default=1, metavar="N",
                   help="collect from N environments at once, each in its own process with its own simulator and "
                        "gateway (default 1; dqn-lstm; no --resume; docs/VECTOR.md)")

    p = sub.add_parser("eval", help="fly a trained model without learning")
    _common(p)
    p.add_argument("--load", type=Path, required=True, help="model.zip of a training run")
    p.add_argument("--full", action="store_true", help=f"the paper's {PAPER_EVAL_EPISODES} episodes")

    p = sub.add_parser("random", help="the Random baseline")
    _common(p)
    p.add_argument("--full", action="store_true", help=f"the paper's {PAPER_TRAIN_EPISODES} episodes")

    p = sub.add_parser("experiment", help="train AITester and Random, evaluate both, report")
    _common(p)
    p.add_argument("--agent", default="dqn-lstm",
                   help="the agent trained and evaluated against Random (default dqn-lstm; e.g. falsifier)")
    p.add_argument("--eval-episodes", type=int, help="evaluation episodes of each approach")
    p.add_argument("--full", action="store_true",
                   help=f"the paper's budget: {PAPER_TRAIN_EPISODES} training, {PAPER_EVAL_EPISODES} evaluation")
    p.add_argument("--name", help="experiment name: results in runs/NAME (default <system>-seed<seed>, or "
                                  "<system>-seeds<first>-<last> with --seeds)")
    p.add_argument("--seeds", type=_seeds, metavar="K,K,...",
                   help="run the experiment once per seed into runs/NAME/seed-K/ and write a summary report over "
                        "the seeds (replaces --seed)")
    p.add_argument("--parallel", type=_positive_int, default=1, metavar="N",
                   help="with --seeds: run N seeds at a time, each in its own process with its own simulator and "
                        "gateway (default 1: one after another; about one core per seed)")
    p.add_argument("--ray", metavar="auto|ADDRESS",
                   help="with --seeds: run each seed as a Ray task on the cluster at ADDRESS (host:port of its head "
                        "node), or 'auto': the one-node cluster started here, else a private one (docs/RAY.md)")
    p.add_argument("--benchmark", choices=("deep",),
                   help="instead: the effectiveness experiment on the deep fault benchmark, every agent of --agents "
                        "for --episodes (default 200) on each of --seeds (default 1-10); aitester/README.md")
    p.add_argument("--agents", type=_benchmark_agents, metavar="A,B,...",
                   help="with --benchmark: the testers flown (default all: aitester, random, aitester-paper, "
                        "masked-random, falsifier, then sb3-dqn, sb3-qrdqn, sb3-recurrentppo)")
    p.add_argument("--system", choices=("ArduCopter", "GCS-CDS"), default="ArduCopter",
                   help="GCS-CDS: instead AITester against CDST on the cockpit display, --episodes each (default "
                        "10 of 20 steps, about 15 minutes; --full: the paper's 100), aitester/README.md")
    p.add_argument("--display-faults", metavar="A,B|none",
                   help="with --system GCS-CDS: display faults switched on (default the paper's four)")

    p = sub.add_parser("report", help="write the report of an experiment or run directory")
    p.add_argument("run_dir", type=Path)
    p.add_argument("--mar-window", type=int, metavar="N",
                   help="moving-average window n of the training curve: it grows from the first episode to n, then "
                        "slides (default 10, aitester.report_plots.DEFAULT_CURVE_WINDOW; the paper's n = 350 is "
                        "drawn too once a run has 350 episodes)")

    p = sub.add_parser("replay", help="re-fly one episode of a run and re-check its constraints")
    p.add_argument("run_dir", type=Path)
    p.add_argument("episode", type=int)
    _where(p)

    p = sub.add_parser("export", help="write one episode of a run as an executable pytest file")
    p.add_argument("run_dir", type=Path)
    p.add_argument("episode", type=int)
    p.add_argument("--out", type=Path, help="file to write (default <run_dir>/tests/test_episode_<N>.py)")

    p = sub.add_parser("fly", help="fly a scripted event sequence and write its samples as an eval-log CSV")
    _common(p, episodes=False, learning=False)
    p.add_argument("--events", required=True,
                   help="comma-separated events of the model, flown in order (e.g. armUAV,takeoff,landUAV)")
    p.add_argument("--csv", type=Path, required=True, help="flight log to write (model-handler eval-log --log)")
    p.add_argument("--tlog", type=Path, help="also record the flight's MAVLink telemetry there, as MAVProxy does")
    p.add_argument("--vehicle", choices=("copter", "plane"), default="copter",
                   help="ArduCopter or ArduPlane (embedded or --sitl); model events the vehicle does not fly are "
                        "never allowed (default copter)")

    p = sub.add_parser("eval-log", help="check a recorded flight (.tlog, DataFlash .bin or eval-log CSV) against "
                                        "the constraints, its states inferred from the log")
    model, constraints = system_files(DEFAULT_SYSTEM)
    p.add_argument("--log", type=Path, required=True, help="the flight log: .tlog, .bin or .csv")
    p.add_argument("--model", type=Path, default=model, help=f"UML model (default {model.relative_to(REPO_ROOT)})")
    p.add_argument("--constraints", type=Path, nargs="+", action="extend", metavar="OCL",
                   help="OCL constraint files, evaluated together (default: the model's system's)")
    p.add_argument("--per-sample", type=Path, metavar="FILE", help="eval-log's verdict of every sample, to FILE")
    p.add_argument("--csv-out", type=Path, metavar="FILE", help="keep the samples converted from the log in FILE")
    p.add_argument("--json", action="store_true", help="eval-log's per-state table as JSON")
    return parser


def _vehicle(args) -> str:
    return args.connect if args.connect else ("sitl" if args.sitl else "embedded")


def _constraints(args) -> tuple[Path, ...]:
    return tuple(args.constraints) if args.constraints else system_files(DEFAULT_SYSTEM)[1]


def _config(args, phase: str, agent: str, episodes: int, default_dir: str) -> RunConfig:
    faults = _airframe_faults(args.faults, "copter") if args.faults is not None else ()
    return RunConfig(run_dir=args.run_dir or RUNS / default_dir, phase=phase, agent=agent, episodes=episodes,
                     seed=args.seed, model=args.model, constraints=_constraints(args), vehicle=_vehicle(args),
                     instance=args.instance, speedup=args.speedup, faults=faults, window=args.window,
                     max_episode_steps=args.max_episode_steps,
                     hyperparameters=dict(args.hp), checkpoint_every=args.checkpoint_every, resume=args.resume,
                     tensorboard=not args.no_tensorboard, progress=not args.no_progress, reward=args.reward,
                     eval_policy=args.eval_policy, eval_epsilon=args.eval_epsilon,
                     eval_temperature=args.eval_temperature)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    if not args.verbose:
        # The autopilot's STATUSTEXTs, which DroneKit logs on "autopilot" (a refused pre-arm check as CRITICAL),
        # are events of the test: steps.csv and run.log record them; the terminal shows them only with -v.
        for handler in logging.getLogger().handlers:
            handler.addFilter(lambda record: record.name != "autopilot")
    stamp = time.strftime("%Y%m%d-%H%M%S")
    if getattr(args, "resume", False) and args.run_dir is None and args.command != "experiment":
        build_parser().error(f"{args.command} --resume needs --run-dir (the run to continue)")
    if getattr(args, "speedup", None) is not None and not args.sitl:
        build_parser().error(f"{args.command} --speedup is SITL's: it needs --sitl")
    if args.command in ("train", "random"):
        from aitester.train import train
        agent = args.agent if args.command == "train" else "random"
        episodes = PAPER_TRAIN_EPISODES if args.full else (args.episodes or 100)
        cfg = _config(args, "train" if args.command == "train" else "random", agent, episodes,
                      f"{args.command}-{agent}-seed{args.seed}-{stamp}")
        cfg.num_envs = getattr(args, "num_envs", 1)
        print(train(cfg))
    elif args.command == "eval":
        from aitester.evaluate import evaluate
        episodes = PAPER_EVAL_EPISODES if args.full else (args.episodes or 10)
        cfg = _config(args, "eval", "dqn-lstm", episodes, f"eval-seed{args.seed}-{stamp}")
        cfg.load = args.load
        print(evaluate(cfg))
    elif args.command == "experiment" and args.system == "GCS-CDS":
        from aitester.cds_experiment import run_from_arguments
        print(run_from_arguments(args, RUNS))
    elif args.command == "experiment" and args.benchmark:
        from aitester.benchmark import DEFAULT_EPISODES, DEFAULT_SEEDS, run_benchmark
        seeds = args.seeds or DEFAULT_SEEDS
        name = args.name or f"{args.benchmark}-benchmark-seeds{seeds[0]}-{seeds[-1]}"
        print(run_benchmark(args.run_dir or RUNS / name, seeds=seeds, episodes=args.episodes or DEFAULT_EPISODES,
                            agents=args.agents, parallel=args.parallel, ray=args.ray))
    elif args.command == "experiment":
        from aitester import experiment
        if args.full:
            train_episodes, eval_episodes = PAPER_TRAIN_EPISODES, PAPER_EVAL_EPISODES
        else:
            train_episodes = args.episodes or experiment.DEFAULT_TRAIN_EPISODES
            eval_episodes = args.eval_episodes or experiment.DEFAULT_EVAL_EPISODES
        system = Path(args.model).stem
        if not args.seeds and (args.parallel > 1 or args.ray):
            build_parser().error("experiment --parallel and --ray run seeds side by side: they need --seeds")
        if args.seeds:
            name = args.name or f"{system}-seeds{args.seeds[0]}-{args.seeds[-1]}"
        else:
            name = args.name or f"{system}-seed{args.seed}"
        base = _config(args, "train", args.agent, train_episodes, name)
        directory = args.run_dir or RUNS / name
        default_faults = experiment.DEFAULT_FAULTS if base.vehicle == "embedded" else ()
        faults = args.faults if args.faults is not None else default_faults
        if args.seeds:
            report = experiment.run_seeds(directory, args.seeds, train_episodes=train_episodes,
                                          eval_episodes=eval_episodes, faults=faults, base=base,
                                          resume=args.resume, parallel=args.parallel, ray=args.ray)
        else:
            report = experiment.run_experiment(directory, train_episodes=train_episodes,
                                               eval_episodes=eval_episodes, seed=args.seed, faults=faults,
                                               base=base, resume=args.resume)
        print(report)
    elif args.command == "report":
        from aitester.report import write_report
        print(write_report(args.run_dir, mar_window=args.mar_window))
    elif args.command == "replay":
        from aitester.replay import replay
        result = replay(args.run_dir, args.episode, vehicle=_vehicle(args), instance=args.instance,
                        speedup=args.speedup)
        return 0 if result.matches else 1
    elif args.command == "fly":
        from aitester.env import UASTestEnv
        from aitester.fly import ScriptError, fly_script, parse_events
        try:
            events = parse_events(args.events)
        except ScriptError as e:
            build_parser().error(str(e))
        env = UASTestEnv(args.model, _constraints(args), vehicle=_vehicle(args), seed=args.seed,
                         faults=_airframe_faults(args.faults or (), args.vehicle), window=args.window,
                         max_episode_steps=max(1, len(events)), instance=args.instance, speedup=args.speedup,
                         airframe=args.vehicle, unflown_events="mask")
        try:
            flight = fly_script(env, events, args.csv, seed=args.seed, tlog=args.tlog)
        except ScriptError as e:
            print(f"aitester fly: {e}", file=sys.stderr)
            return 2
        finally:
            env.close()
        print(f"{flight.path}: {flight.rows} samples of {len(flight.steps)} events"
              + (f" (the flight ended: {flight.ended})" if flight.ended else ""))
    elif args.command == "eval-log":
        from aitester.offline import FlightLogError, evaluate_log
        try:
            return evaluate_log(args.log, args.model, _constraints(args), csv_out=args.csv_out,
                                per_sample=args.per_sample, json=args.json)
        except FlightLogError as e:
            print(f"aitester eval-log: {e}", file=sys.stderr)
            return 2
    elif args.command == "export":
        from aitester.export import export_test
        out = args.out or Path(args.run_dir) / "tests" / f"test_episode_{args.episode}.py"
        print(export_test(args.run_dir, args.episode, out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
