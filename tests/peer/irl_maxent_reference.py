"""Peer values for pedirl's MaxEnt and MaxCausalEnt IRL (tests/tabular.rs).

Reads the MDP, demonstrations and optimizer settings that pedirl writes to
tests/fixtures/tabular/irl_maxent_input.json (rewrite it with
`PEDIRL_BLESS=1 cargo test --release --test tabular peer_input`), runs
irl-maxent's `maxent.irl` and `maxent.irl_causal` and writes the
recovered rewards to tests/fixtures/tabular/irl_maxent.json. Run from the
repository root when the problem changes:

    pip install irl-maxent
    python3 tests/peer/irl_maxent_reference.py

Settings shared with the Rust side: one-hot features, constant initial
weights, plain gradient ascent (`optimizer.Sga`) with the same learning
rate for exactly the same number of steps. irl-maxent stops when the
weights stop changing; the `FixedSteps` optimizer below makes the steps
after the last one no-ops, so its loop ends after exactly `iterations`
steps. Its inner loops (forward pass, soft value iteration) run to 1e-12.

Two adaptations, both outside irl-maxent's algorithms:
- MaxEnt's backward pass divides by the terminal states' partition
  function, which is 0/0 when a terminal state has no outgoing
  transitions (pedirl's terminal states have none). pedirl's MaxEnt makes
  terminal states absorbing in the backward pass, so the tensor given to
  `maxent.irl` has self-loops there. Its forward pass cuts them anyway.
- irl-maxent 0.1.0 uses `np.float`, removed in NumPy 1.24; it is aliased
  to `float`.
"""

import json
from importlib.metadata import version
from pathlib import Path

import numpy as np

if not hasattr(np, "float"):
    np.float = float  # irl-maxent 0.1.0 predates NumPy 1.24

from irl_maxent import maxent, optimizer
from irl_maxent.trajectory import Trajectory

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "tabular"
INNER_EPS = 1e-12


class FixedSteps(optimizer.Sga):
    """Plain gradient ascent that stops moving after `steps` steps."""

    def __init__(self, lr, steps):
        super().__init__(lr)
        self.steps = steps

    def step(self, grad, *args, **kwargs):
        if self.k < self.steps:
            super().step(grad, *args, **kwargs)


def main():
    problem = json.loads((FIXTURES / "irl_maxent_input.json").read_text())
    # pedirl: p[s][a][s']; irl-maxent: p[s, s', a].
    p = np.transpose(np.array(problem["p_transition"]), (0, 2, 1))
    terminal = problem["terminal"]
    features = np.array(problem["features"])
    trajectories = [Trajectory([tuple(t) for t in tr]) for tr in problem["trajectories"]]
    lr, steps = problem["learning_rate"], problem["iterations"]
    init = optimizer.Constant(problem["initial_weight"])

    p_absorbing = p.copy()
    for s in terminal:
        p_absorbing[s, s, :] = 1.0
    reward_maxent = maxent.irl(
        p_absorbing, features, terminal, trajectories, FixedSteps(lr, steps), init, eps=0.0, eps_esvf=INNER_EPS
    )
    reward_mce = maxent.irl_causal(
        p, features, terminal, trajectories, FixedSteps(lr, steps), init, problem["discount"],
        eps=0.0, eps_svf=INNER_EPS, eps_lap=INNER_EPS,
    )
    out = {
        "irl_maxent_version": version("irl-maxent"),
        "numpy_version": np.__version__,
        "maxent_reward": reward_maxent.tolist(),
        "mce_reward": reward_mce.tolist(),
    }
    (FIXTURES / "irl_maxent.json").write_text(json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
