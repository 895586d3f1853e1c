"""`coachlab robot train|unlearning|bench|table|credit|live|evaluate`: the simulated TurtleBot case study.

Thin wrappers over study.robot.experiments.train*; all figures are simulated seconds of a
seeded run, so the same command prints the same numbers (wall_seconds aside).
"""

from __future__ import annotations

import json
from pathlib import Path

from server.cli import DATABASE_URL_HELP, UsageError, check_range, out_folder
from study.robot.readings import PIECES, READINGS

BEHAVIORS = ("push-pull", "hide", "follow", "alternate", "cylinder")
ALGORITHMS = ("coach", "tamer")
REMOVABLE = tuple(piece for piece in PIECES if any(piece in own for own in READINGS.values()))
"""The pieces --without can take out: those some reading has (trace-as-coded is only ever added)."""
BEHAVIOR_HELP = {  # the paper's five behaviours, as the scripted trainer rewards them
    "push-pull": "drive to the ball when it is far, back away when it is near",
    "hide": "back away from the ball when it is near, turn away when it is far, then stay hidden",
    "follow": "drive to the ball and stay with it",
    "alternate": "drive to whichever object is ahead, turning on (ccw) at each: ball, cylinder, ball, ...",
    "cylinder": "drive to the cylinder, taught by luring: the ball leads the robot there (+4 on arrival)",
}


def register(subparsers) -> None:
    p = subparsers.add_parser("robot", help="train and score the simulated TurtleBot (the paper's case study)")
    sub = p.add_subparsers(dest="robot_command", required=True, metavar="ACTION")

    t = sub.add_parser("train", help="train one behaviour with a scripted trainer, then score the greedy policy",
                       description="Train one behaviour with a scripted trainer in simulated time, then score the "
                                   "greedy policy. Behaviours: " + "; ".join(f"{b}: {h}" for b, h in BEHAVIOR_HELP.items()) + ".")
    t.add_argument("--behavior", required=True, choices=BEHAVIORS,
                   help="; ".join(f"{b}: {h}" for b, h in BEHAVIOR_HELP.items()))
    t.add_argument("--algorithm", required=True, choices=ALGORITHMS)
    t.add_argument("--seconds", type=float, default=120.0, help="simulated training seconds (default 120)")
    t.add_argument("--seed", type=int, default=0, help="seeds scene, agent, trainer and evaluation (default 0)")
    t.add_argument("--episodes", type=int, default=8, help="greedy evaluation episodes (default 8)")
    t.add_argument("--format", choices=("md", "json"), default="md", help="md (default) or one JSON object")
    t.add_argument("--out", type=Path, help="folder for agent.npz, result.json and trajectory.png")
    t.add_argument("--agent-config", metavar="JSON",
                   help="the learner's settings to change, as JSON (e.g. '{\"alpha\": 0.3}')")
    t.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    _trainer_flag(t)
    _reading_flags(t)
    t.set_defaults(handler=run_train)

    u = sub.add_parser("unlearning", help="the paper's unlearning scenario (one +1 for staying)")
    u.add_argument("--algorithm", required=True, choices=ALGORITHMS)
    u.add_argument("--seed", type=int, default=0, help="seeds agent and trainer (default 0)")
    u.add_argument("--format", choices=("md", "json"), default="md", help="md (default) or one JSON object")
    u.set_defaults(handler=run_unlearning)

    b = sub.add_parser("bench", help="milliseconds per decision step, stage by stage")
    b.add_argument("--steps", type=int, default=3000, help="decision steps timed (default 3000)")
    b.add_argument("--format", choices=("md", "json"), default="md", help="md (default) or one JSON object")
    b.set_defaults(handler=run_bench)

    tb = sub.add_parser("table", help="every behaviour x algorithm x seed, and the unlearning scenario")
    tb.add_argument("--seeds", type=int, default=10, help="how many seeds per behaviour and algorithm (default 10)")
    tb.add_argument("--first-seed", type=int, default=0, help="the first of them (default 0: seeds 0..N-1)")
    tb.add_argument("--seconds", type=float, default=120.0, help="simulated training seconds per run (default 120)")
    tb.add_argument("--workers", type=int, default=2, help="processes running seeds in parallel (default 2)")
    tb.add_argument("--cluster", metavar="ADDRESS",
                    help="run the runs on the Dask scheduler at ADDRESS (e.g. tcp://10.0.0.5:8786) instead of --workers "
                         "local processes; the same results (docs/robot.md)")
    tb.add_argument("--format", choices=("md", "json"), default="md", help="md (default) or one JSON object")
    tb.add_argument("--behavior", choices=BEHAVIORS, action="append", help="repeatable; default: all five")
    tb.add_argument("--algorithm", choices=ALGORITHMS, action="append", help="repeatable; default: both")
    tb.add_argument("--coach-config", metavar="JSON", help="COACH's settings to change (RealtimeCoachConfig fields)")
    tb.add_argument("--tamer-config", metavar="JSON", help="TAMER's settings to change (RealtimeTamerConfig fields)")
    tb.add_argument("--no-unlearning", action="store_true",
                    help="leave out the unlearning scenario (it keeps its own trainer whoever trains the table)")
    tb.add_argument("--no-ceiling", action="store_true",
                    help="leave out the ceiling fit (it depends on the robot's settings only, not on trainer or learner)")
    tb.add_argument("--ablation", action="store_true",
                    help="instead: the training runs for the reading and for each single piece added to or taken from "
                         "it (default --algorithm coach)")
    _trainer_flag(tb)
    _reading_flags(tb)
    tb.set_defaults(handler=run_table)

    c = sub.add_parser("credit", help="does the decision COACH credits with a press deserve it? (a diagnostic)")
    c.add_argument("--behavior", choices=BEHAVIORS, action="append",
                   help="behaviour to replay (repeatable; default: all five)")
    c.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 per behaviour (default 5)")
    c.add_argument("--seconds", type=float, default=120.0, help="simulated training seconds per run (default 120)")
    c.add_argument("--format", choices=("md", "json"), default="md", help="md (default) or one JSON object")
    c.add_argument("--coach-config", metavar="JSON", help="COACH's settings to change (RealtimeCoachConfig fields)")
    _trainer_flag(c, profiles=False)
    _reading_flags(c)
    c.set_defaults(handler=run_credit)

    lv = sub.add_parser("live", help="train a live session over its WebSocket with the scripted trainer (docs/live.md)")
    lv.add_argument("--url", required=True, help="the server, e.g. http://127.0.0.1:8000")
    lv.add_argument("--behavior", required=True, choices=BEHAVIORS)
    lv.add_argument("--algorithm", choices=ALGORITHMS, default="coach", help="for a new session (default coach)")
    lv.add_argument("--seed", type=int, default=0, help="the new session's seed and the trainer's (default 0)")
    lv.add_argument("--seconds", type=float, default=120.0, help="seconds of training, on --clock (default 120)")
    lv.add_argument("--clock", choices=("wall", "session"), default="wall",
                    help="wall (default): wall-clock seconds, pauses included; session: the session's simulated "
                         "seconds, the same training however loaded the server is")
    lv.add_argument("--session", metavar="SESSION_ID", help="drive this existing session (with its --token)")
    lv.add_argument("--token", help="the session's token with --session; otherwise a token allowed to create one")
    lv.add_argument("--reading", choices=tuple(READINGS), default="paper",
                    help="for a new session: paper (default), authors or live (docs/robot.md)")
    lv.add_argument("--format", choices=("md", "json"), default="md", help="md (default) or one JSON object")
    from study.robot.people import TRAINERS

    lv.add_argument("--trainer", choices=TRAINERS, default="scripted",
                    help="who trains: scripted (default) or a person-like profile (see robot table --help)")
    lv.set_defaults(handler=run_live)

    ev = sub.add_parser("evaluate", help="score a live session's robot as it is now (greedy, fresh placements)")
    ev.add_argument("session_id", metavar="SESSION_ID")
    ev.add_argument("--behavior", required=True, choices=BEHAVIORS)
    ev.add_argument("--episodes", type=int, default=8, help="greedy evaluation episodes (default 8)")
    ev.add_argument("--database-url", help=DATABASE_URL_HELP)
    ev.add_argument("--format", choices=("md", "json"), default="md", help="md (default) or one JSON object")
    ev.set_defaults(handler=run_evaluate)


def _trainer_flag(parser, profiles: bool = True) -> None:
    parser.add_argument("--trainer-config", metavar="JSON",
                        help="the trainer's settings to change, as JSON (TrainerConfig fields for the scripted trainer, "
                             "PersonConfig fields for a person profile)")
    if profiles:
        from study.robot.people import PROFILE_NOTES, TRAINERS

        parser.add_argument("--trainer", choices=TRAINERS, default="scripted",
                            help="who trains: scripted (default) or a person-like profile: "
                                 + "; ".join(f"{k}: {v}" for k, v in PROFILE_NOTES.items()))


def _reading_flags(parser) -> None:
    parser.add_argument("--reading", choices=tuple(READINGS), default="paper",
                        help="paper (the paper's text, default), authors (their public robot code) or live (the COACH people "
                             "can teach in a few minutes); docs/robot.md")
    parser.add_argument("--with", dest="with_", choices=tuple(PIECES), action="append", default=[], metavar="PIECE",
                        help=f"add one piece of a reading (repeatable): {', '.join(PIECES)}")
    parser.add_argument("--without", choices=REMOVABLE, action="append", default=[], metavar="PIECE",
                        help=f"take one of the reading's pieces out (repeatable): {', '.join(REMOVABLE)}")
    parser.add_argument("--robot-config", metavar="JSON",
                        help="the robot's settings to change (RobotConfig fields: speeds, command_period, features)")


def _reading(args, agents: dict) -> tuple[tuple, dict, dict]:
    """The reading's pieces, its settings with the command's own overrides on top (all checked), and
    the command's own robot overrides."""
    from study.agents.realtime_coach import RealtimeCoachConfig
    from study.agents.realtime_tamer import RealtimeTamerConfig
    from study.checks import settings_from
    from study.robot.readings import pieces, settings_of
    from study.robot.turtlebot import RobotConfig

    try:
        names = pieces(args.reading, args.with_, args.without)
    except ValueError as e:
        raise UsageError(str(e)) from None
    robot = _overrides(args.robot_config, RobotConfig, "--robot-config")
    configs = settings_of(names, {**agents, "robot": robot})
    for who, cls in (("coach", RealtimeCoachConfig), ("tamer", RealtimeTamerConfig), ("robot", RobotConfig)):
        try:
            settings_from(cls, configs[who])
        except ValueError as e:
            raise UsageError(f"reading {args.reading} with the settings given: {e}") from None
    return names, configs, robot


def _overrides(text: str | None, settings_class, flag: str) -> dict:
    """A JSON object of settings to change; the settings class checks names, kinds and ranges."""
    from study.checks import overrides_from_json

    if text is None:
        return {}
    try:
        return overrides_from_json(text, settings_class)
    except ValueError as e:
        raise UsageError(f"{flag}: {e}") from None


def _agent_overrides(text: str | None, algorithm: str, flag: str) -> dict:
    from study.agents.realtime_coach import RealtimeCoachConfig
    from study.agents.realtime_tamer import RealtimeTamerConfig

    return _overrides(text, RealtimeCoachConfig if algorithm == "coach" else RealtimeTamerConfig, flag)


def _trainer_overrides(text: str | None, profile: str = "scripted") -> dict:
    from study.robot.people import PersonConfig
    from study.robot.trainers import TrainerConfig

    return _overrides(text, TrainerConfig if profile == "scripted" else PersonConfig, "--trainer-config")


MAX_SECONDS = 3600.0  # an hour of simulated training; the paper trained each behaviour in under two minutes
MAX_COUNT = 1_000_000


def _seconds(value: float) -> None:
    if not (0 < value <= MAX_SECONDS):  # also refuses nan and inf
        raise UsageError(f"--seconds must be more than 0 and at most {MAX_SECONDS:g}, not {value}")


def _count(value: int, name: str) -> None:
    check_range(value, f"--{name}", 1, MAX_COUNT)


def run_train(args) -> int:
    _seconds(args.seconds)
    _count(args.episodes, "episodes")
    check_range(args.seed, "--seed", 0)
    if args.out is not None:
        out_folder(args.out)
    import sys

    from tqdm import tqdm

    from study.robot.experiments.train import (
        RunSettings,
        format_train,
        run,
        settings_label,
    )

    agent = _agent_overrides(args.agent_config, args.algorithm, "--agent-config")
    trainer = _trainer_overrides(args.trainer_config, args.trainer)
    names, configs, _ = _reading(args, {args.algorithm: agent})
    settings = RunSettings(behavior=args.behavior, algorithm=args.algorithm, seconds=args.seconds,
                           seed=args.seed, eval_episodes=args.episodes, agent=configs[args.algorithm], trainer=trainer,
                           robot=configs["robot"], reading=args.reading, pieces=names, person=args.trainer)
    with tqdm(total=args.seconds, unit="sim s", file=sys.stderr, disable=args.no_progress, desc="train",
              bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} simulated s [{elapsed}<{remaining}]") as bar:
        r = run(settings, out=args.out, progress=lambda s: bar.update(min(s, bar.total - bar.n)))  # the last step may overshoot
    label = settings_label(args.reading, names, {args.algorithm: configs[args.algorithm], "robot": configs["robot"],
                                                 "trainer": trainer})
    if args.trainer != "scripted":
        label += f"; trainer {args.trainer}"
    print(json.dumps(r) if args.format == "json" else format_train(r, label, args.out))
    return 0


def run_unlearning(args) -> int:
    from study.robot.experiments.unlearning import format_unlearning, unlearning

    check_range(args.seed, "--seed", 0)
    r = unlearning(args.algorithm, args.seed)
    out = {k: r[k] for k in ("algorithm", "before", "after", "unlearned", "stay_margin", "single_reward_given")} | {
        "seed": r["seed"], "feedback": r["feedback"]}
    print(json.dumps(out) if args.format == "json" else format_unlearning(r))
    return 0


def run_bench(args) -> int:
    from study.robot.experiments.bench import bench, format_bench

    _count(args.steps, "steps")
    r = bench(steps=args.steps)
    print(json.dumps(r) if args.format == "json" else format_bench(r))
    return 0


def run_table(args) -> int:
    _count(args.seeds, "seeds")
    check_range(args.first_seed, "--first-seed", 0)
    _seconds(args.seconds)
    _count(args.workers, "workers")
    from study.robot.experiments.table import (
        ablation,
        format_ablation,
        format_table,
        table,
    )

    algorithms = tuple(dict.fromkeys(args.algorithm or (("coach",) if args.ablation else ALGORITHMS)))
    for name in ALGORITHMS:
        if getattr(args, f"{name}_config") is not None and name not in algorithms:
            raise UsageError(f"--{name}-config is given but --algorithm leaves {name} out")
    if args.ablation and (args.with_ or args.without):
        raise UsageError("--ablation makes every single change of the reading itself: drop --with / --without")
    configs = {"coach": _agent_overrides(args.coach_config, "coach", "--coach-config"),
               "tamer": _agent_overrides(args.tamer_config, "tamer", "--tamer-config")}
    _, _, robot = _reading(args, configs)  # checks the combination; table() builds it again per run
    common = dict(seeds=args.seeds, seconds=args.seconds, workers=args.workers,
                  behaviors=tuple(dict.fromkeys(args.behavior or BEHAVIORS)), algorithms=algorithms,
                  agent_configs=configs, trainer_config=_trainer_overrides(args.trainer_config, args.trainer),
                  first_seed=args.first_seed, reading=args.reading, robot_config=robot, person=args.trainer,
                  cluster=args.cluster)
    from study.cluster import ClusterError

    try:
        if args.ablation:
            r = ablation(**common)
        else:
            r = table(**common, with_=tuple(args.with_), without=tuple(args.without),
                      unlearning_runs=not args.no_unlearning, ceiling_fit=not args.no_ceiling)
    except ClusterError as exc:
        raise UsageError(f"--cluster: {exc}") from None
    print(json.dumps(r) if args.format == "json" else (format_ablation if args.ablation else format_table)(r))
    return 0


def run_credit(args) -> int:
    _count(args.seeds, "seeds")
    _seconds(args.seconds)
    from study.robot.experiments.credit import JournalTrainer, credit, format_credit
    from study.robot.experiments.train import settings_label
    from study.robot.trainers import TrainerConfig

    agent = _agent_overrides(args.coach_config, "coach", "--coach-config")
    trainer = _trainer_overrides(args.trainer_config)
    try:
        JournalTrainer(TrainerConfig(**trainer))
    except ValueError as e:
        raise UsageError(f"--trainer-config: {e}") from None
    names, configs, _ = _reading(args, {"coach": agent})
    results = [credit(b, range(args.seeds), args.seconds, configs["coach"], trainer, configs["robot"])
               for b in dict.fromkeys(args.behavior or BEHAVIORS)]
    if args.format == "json":
        print(json.dumps({"results": results}))
    else:
        label = settings_label(args.reading, names, {"coach": configs["coach"], "robot": configs["robot"],
                                                     "trainer": trainer})
        print(f"COACH, {args.seeds} seeds, {args.seconds:g} simulated s each; settings: {label}.\n")
        print(format_credit(results))
    return 0


def run_live(args) -> int:
    from study.live.socket_trainer import LiveError, create_session, drive

    _seconds(args.seconds)
    check_range(args.seed, "--seed", 0, 2**31 - 1)
    if args.session is not None and args.token is None:
        raise UsageError("--session needs the session's --token")
    try:
        if args.session is None:
            made = create_session(args.url, args.algorithm, args.seed, token=args.token, label=f"robot live {args.behavior}",
                                  reading=args.reading)
            session_id, token = made["session_id"], made["token"]
        else:
            session_id, token = args.session, args.token
        r = drive(args.url, session_id, token, args.behavior, args.seconds, args.seed, clock=args.clock,
                  person=None if args.trainer == "scripted" else args.trainer)
    except (LiveError, OSError) as exc:  # httpx's and websockets' errors are OSErrors or say why
        raise UsageError(f"live session at {args.url}: {exc}") from None
    except Exception as exc:
        if type(exc).__module__.split(".")[0] not in ("websockets", "httpx"):
            raise
        raise UsageError(f"live session at {args.url}: {exc}") from None
    out = vars(r)
    if args.format == "json":
        print(json.dumps(out))
    else:
        print(f"# robot live: {args.behavior} on session {r.session_id}\n\n"
              f"- {r.wall_seconds:g} s of wall time, {r.sim_seconds:g} simulated s, {r.frames} frames received\n"
              f"- presses sent {r.sent}, acknowledged {r.acked}; refused messages: {len(r.errors)}\n"
              f"- score it: coachlab robot evaluate {r.session_id} --behavior {args.behavior}")
    return 0


def run_evaluate(args) -> int:
    from server.cli.replay import load
    from server.cli.serve import settings_from
    from server.live import store
    from study.robot import scoring

    _count(args.episodes, "episodes")
    live, row = load(settings_from(args).database_url, args.session_id,
                     lambda session, row: (store.recover(session=session, row=row)[0], store.status(row) | {"seed": row.seed}))
    score = scoring.evaluate(live.agent, args.behavior, args.episodes, seed=row["seed"] + 10_000,
                             robot=live.env.config)  # the session's reading's robot
    out = {"session_id": args.session_id, "behavior": args.behavior, "algorithm": row["algorithm"], "seed": row["seed"],
           "step": row["step"], "t": row["t"], "feedback": row["feedback"], **score}
    if args.format == "json":
        print(json.dumps(out))
    else:
        ok = sum(score["episodes"])
        print(f"# robot evaluate: {args.behavior}, live session {args.session_id} ({row['algorithm']}, seed {row['seed']})\n\n"
              f"- trained for {row['step']} decisions ({row['t']:g} simulated s); feedback {row['feedback']}\n"
              f"- success: {score['success']:.2f} ({ok}/{len(score['episodes'])} greedy evaluation episodes, "
              f"the placements `coachlab robot train --seed {row['seed']}` is scored on)")
    return 0
