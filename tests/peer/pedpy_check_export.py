"""Loads a pedirl export with PedPy itself and prints PedPy's individual
speeds as JSON (tests/suite/ecosystem.rs compares them with pedirl's).

    python pedpy_check_export.py pedpy-txt FILE FRAME_STEP...
    python pedpy_check_export.py jupedsim-sqlite FILE FRAME_STEP...

Prints {"frame_rate": F, "rows": N, "walkable_area": A or null,
"speeds": {"n": [[id, frame, speed], ...]}} with speeds from
`pedpy.compute_individual_speed(frame_step=n)` and its default border
handling (BORDER_EXCLUDE), sorted by id and frame; walkable_area is the
area in m^2 of the JuPedSim file's geometry as PedPy loads it.
"""

import json
import pathlib
import sys

import pedpy


def main():
    kind, file, steps = sys.argv[1], pathlib.Path(sys.argv[2]), [int(s) for s in sys.argv[3:]]
    area = None
    if kind == "pedpy-txt":
        traj = pedpy.load_trajectory_from_txt(trajectory_file=file)
    elif kind == "jupedsim-sqlite":
        traj = pedpy.load_trajectory_from_jupedsim_sqlite(trajectory_file=file)
        area = pedpy.load_walkable_area_from_jupedsim_sqlite(trajectory_file=file).polygon.area
    else:
        raise SystemExit(f"unknown kind {kind}")
    speeds = {}
    for n in steps:
        speed = pedpy.compute_individual_speed(
            traj_data=traj,
            frame_step=n,
            speed_calculation=pedpy.SpeedCalculation.BORDER_EXCLUDE,
        ).sort_values(["id", "frame"])
        speeds[str(n)] = [[int(r.id), int(r.frame), float(r.speed)] for r in speed.itertuples()]
    print(
        json.dumps(
            {
                "pedpy": pedpy.__version__,
                "frame_rate": traj.frame_rate,
                "rows": len(traj.data),
                "walkable_area": area,
                "speeds": speeds,
            }
        )
    )


if __name__ == "__main__":
    main()
