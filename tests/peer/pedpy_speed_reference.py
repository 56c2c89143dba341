"""Peer values for pedirl's individual speed (tests/suite/analysis.rs).

Loads tests/fixtures/analysis/pedpy_speed_trajectories.txt (PeTrack text,
`id frame x y z` in centimetres at 16 fps, as the Juelich archive
publishes) with PedPy's own loader, computes PedPy's individual speed for
a few frame steps with its default border handling (BORDER_EXCLUDE: no
speed where the window would leave the trajectory) and writes them to
tests/fixtures/analysis/pedpy_speed.json. Run from the repository root
when the trajectories or frame steps change:

    python3 -m venv /tmp/pedpy-venv
    /tmp/pedpy-venv/bin/pip install pedpy==1.5.1
    /tmp/pedpy-venv/bin/python tests/peer/pedpy_speed_reference.py

pedirl's `individual_speeds(trajectory, frame_step)` must reproduce every
value; frame step 8 at 16 fps is the 1 s window `pedirl compare` uses by
default (PedPy's Delta t = 2 n / fps).
"""

import json
from importlib.metadata import version
from pathlib import Path

import pedpy

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "analysis"
TRAJECTORIES = FIXTURES / "pedpy_speed_trajectories.txt"
OUT = FIXTURES / "pedpy_speed.json"
# 1: every pair of neighbours' neighbours; 4: about 0.5 s; 8: 1 s at 16 fps.
FRAME_STEPS = [1, 4, 8]


def compact_json(reference):
    """Indented JSON with one [id, frame, speed] triple per line."""
    text = json.dumps({k: v for k, v in reference.items() if k != "cases"}, indent=1)[:-2]
    cases = []
    for case in reference["cases"]:
        rows = ",\n   ".join(json.dumps(row) for row in case["speeds"])
        cases.append(f'  {{"frame_step": {case["frame_step"]}, "speeds": [\n   {rows}\n  ]}}')
    return text + ',\n "cases": [\n' + ",\n".join(cases) + "\n ]\n}"


def main():
    traj = pedpy.load_trajectory_from_txt(trajectory_file=TRAJECTORIES)
    cases = []
    for frame_step in FRAME_STEPS:
        speed = pedpy.compute_individual_speed(
            traj_data=traj,
            frame_step=frame_step,
            speed_calculation=pedpy.SpeedCalculation.BORDER_EXCLUDE,
        ).sort_values(["id", "frame"])
        cases.append(
            {
                "frame_step": frame_step,
                # [id, frame, speed in m/s], sorted by id and frame.
                "speeds": [[int(row.id), int(row.frame), float(row.speed)] for row in speed.itertuples()],
            }
        )
    reference = {
        "generator": "tests/peer/pedpy_speed_reference.py",
        "pedpy": version("pedpy"),
        "trajectories": TRAJECTORIES.name,
        "frame_rate": float(traj.frame_rate),
        "speed_calculation": "BORDER_EXCLUDE",
        "cases": cases,
    }
    OUT.write_text(compact_json(reference) + "\n")
    print(f"wrote {OUT} ({sum(len(c['speeds']) for c in cases)} speeds)")


if __name__ == "__main__":
    main()
