"""Runs a JuPedSim model in a pedirl scenario's geometry and writes the
JuPedSim SQLite trajectory file that `pedirl import --format
jupedsim-sqlite` reads (docs/ecosystem.md has the whole round trip).

    python jupedsim_hermes_bo.py --wkt area.wkt --starts real.txt \\
        --goal 14.95 1.2 0.8 --model cfsm --out cfsm.sqlite

--wkt: the walkable area, as `pedirl scenario wkt hermes-bo --out area.wkt`
writes it. --starts: PedPy text of the real traces (`pedirl export --format
pedpy-txt real.mcap --scenario hermes-bo --selected`): every pedestrian
becomes one agent, added at its first tracked position at its first
tracked time. --goal: the scenario's goal disc (x y radius), the agents'
exit. The model runs with JuPedSim's default parameters; the agents
interact with each other, as the recorded people did (the opposing flow
is not in the scenario, so not here either).
"""

import argparse
import pathlib

import jupedsim as jps
import pedpy
import shapely

MODELS = {
    # name: (model, agent parameters)
    "cfsm": (jps.CollisionFreeSpeedModel, jps.CollisionFreeSpeedModelAgentParameters),
    "avm": (jps.AnticipationVelocityModel, jps.AnticipationVelocityModelAgentParameters),
    "sfm": (jps.SocialForceModel, jps.SocialForceModelAgentParameters),
}
# JuPedSim's defaults: 0.01 s steps, every 4th written (25 fps).
DT = 0.01
EVERY_NTH_FRAME = 4
# Agents still walking after this long (simulated seconds from the first
# agent's entry; --max-seconds) are left where they are.
MAX_SECONDS = 120.0
# Segments of the goal disc's polygon.
GOAL_SEGMENTS = 32
# JuPedSim removes an agent in the step it enters its exit, so the last
# position written (every 0.04 s, about 0.05 m of walk) may lie just before
# it. The exit is the goal disc shrunk by this much, so that every agent
# that reaches the exit has a written position inside pedirl's goal disc,
# where pedirl's own rollouts end.
EXIT_INSET = 0.1


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--wkt", type=pathlib.Path, required=True)
    ap.add_argument("--starts", type=pathlib.Path, required=True)
    ap.add_argument("--goal", type=float, nargs=3, metavar=("X", "Y", "RADIUS"), required=True)
    ap.add_argument("--model", choices=sorted(MODELS), default="cfsm")
    ap.add_argument(
        "--desired-speed",
        choices=["default", "real"],
        default="default",
        help="the model's default desired speed, or each pedestrian's mean recorded speed",
    )
    ap.add_argument(
        "--max-seconds",
        type=float,
        default=MAX_SECONDS,
        help="simulated seconds from the first agent's entry after which agents still walking are left "
        "(the HERMES runs last under a minute; the ETH scene's walkers enter over about 13 minutes)",
    )
    ap.add_argument("--out", type=pathlib.Path, required=True)
    args = ap.parse_args()

    area = shapely.from_wkt(args.wkt.read_text())
    traj = pedpy.load_trajectory_from_txt(trajectory_file=args.starts)
    real, fps = traj.data.sort_values(["id", "frame"]), traj.frame_rate
    first = real.groupby("id").first()
    # Mean recorded speed: path length over duration.
    step = (real.groupby("id").x.diff() ** 2 + real.groupby("id").y.diff() ** 2) ** 0.5
    length = step.groupby(real.id).sum()
    duration = (real.groupby("id").frame.max() - real.groupby("id").frame.min()) / fps
    speed = length / duration
    pending = sorted((row.frame / fps, (row.x, row.y), speed[i]) for i, row in first.iterrows())

    model, parameters = MODELS[args.model]
    sim = jps.Simulation(
        model=model(),
        geometry=area,
        dt=DT,
        trajectory_writer=jps.SqliteTrajectoryWriter(output_file=args.out, every_nth_frame=EVERY_NTH_FRAME),
    )
    gx, gy, radius = args.goal
    exit_id = sim.add_exit_stage(shapely.Point(gx, gy).buffer(radius - EXIT_INSET, quad_segs=GOAL_SEGMENTS // 4))
    journey = sim.add_journey(jps.JourneyDescription([exit_id]))
    t0 = pending[0][0]
    added, delays = 0, []
    while (pending or sim.agent_count() > 0) and sim.elapsed_time() < args.max_seconds:
        waiting = []
        for due, position, real_speed in pending:
            if due - t0 > sim.elapsed_time():
                waiting.append((due, position, real_speed))
                continue
            chosen = {"desired_speed": real_speed} if args.desired_speed == "real" else {}
            try:
                sim.add_agent(parameters(position=position, journey_id=journey, stage_id=exit_id, **chosen))
            except RuntimeError as e:
                # The model refuses an agent overlapping another (the
                # recorded heads come closer than two radii at the
                # entrance): it enters as soon as there is room.
                if "too close" not in str(e):
                    raise
                waiting.append((due, position, real_speed))
                continue
            added += 1
            delays.append(sim.elapsed_time() - (due - t0))
        pending = waiting
        sim.iterate()
    late = sum(d > DT for d in delays)
    print(
        f"{args.model} ({args.desired_speed} desired speed): {added} agents ({late} entered later than recorded, by at most "
        f"{max(delays, default=0):.2f} s, waiting for room), {sim.agent_count()} still walking after "
        f"{sim.elapsed_time():.1f} s; wrote {args.out}"
    )


if __name__ == "__main__":
    main()
