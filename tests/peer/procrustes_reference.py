"""Peer values for pedirl's Procrustes code (tests/analysis.rs).

Computes scipy.spatial.procrustes disparities for fixed point sets and
writes them to tests/fixtures/analysis/procrustes_scipy.json. Run once,
from the repository root, when the cases change:

    pip install scipy
    python3 tests/peer/procrustes_reference.py

scipy allows reflections, so these are the values pedirl's
`procrustes(a, b, allow_reflection = true)` must reproduce.
"""

import json
import math
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial import procrustes

OUT = Path(__file__).resolve().parents[1] / "fixtures" / "analysis" / "procrustes_scipy.json"


def curve(values):
    """A vector drawn as a curve (index i, value f_i), as in the study."""
    return [[float(i), float(v)] for i, v in enumerate(values)]


def cases():
    triangle = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    quad = [[0.0, 0.0], [2.0, 0.0], [2.0, 1.0], [0.0, 3.0]]
    angle = 0.7
    c, s = math.cos(angle), math.sin(angle)
    quad_moved = [[2.5 * (c * x - s * y) + 1.0, 2.5 * (s * x + c * y) - 3.0] for x, y in quad]
    quad_mirrored = [[-x, y] for x, y in quad]
    zigzag = [[float(i), float(i % 2)] for i in range(8)]
    arc = [[math.cos(t), math.sin(t)] for t in np.linspace(0.0, math.pi, 8)]
    line = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]
    corner = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]
    f_demo = [abs(math.sin(0.3 * i)) + 0.1 for i in range(16)]
    f_pi = [v * (1.0 + 0.05 * math.cos(i)) for i, v in enumerate(f_demo)]
    rng = np.random.default_rng(5)
    cloud_a = rng.normal(size=(12, 2)).tolist()
    cloud_b = rng.normal(size=(12, 2)).tolist()
    return [
        ("triangle_vs_itself", triangle, triangle),
        ("quad_vs_rotated_scaled_translated", quad, quad_moved),
        ("quad_vs_mirrored", quad, quad_mirrored),
        ("zigzag_vs_arc", zigzag, arc),
        ("line_vs_corner", line, corner),
        ("feature_curves", curve(f_demo), curve(f_pi)),
        ("random_clouds", cloud_a, cloud_b),
    ]


def main():
    records = []
    for name, a, b in cases():
        _, _, disparity = procrustes(np.array(a), np.array(b))
        records.append({"name": name, "a": a, "b": b, "disparity": float(disparity)})
    doc = {
        "generator": "tests/peer/procrustes_reference.py",
        "scipy_version": scipy.__version__,
        "numpy_version": np.__version__,
        "note": "scipy.spatial.procrustes disparity (reflections allowed)",
        "cases": records,
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(doc, indent=1) + "\n")
    for r in records:
        print(f"{r['name']:36s} {r['disparity']:.17g}")


if __name__ == "__main__":
    main()
