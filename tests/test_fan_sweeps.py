"""Tests of the Fan et al. robustness sweeps (reproductions/fan/sweeps.py): the points and the exact noise model."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from consensus_verify.runner import import_paper_module

FAN = Path(__file__).resolve().parents[1] / "reproductions" / "fan"
sweeps = import_paper_module(FAN, "sweeps")
DATA = tomllib.loads((FAN / "published.toml").read_text(encoding="utf-8"))
K0 = [[0.107, -0.109, -0.061], [0.107, 0.109, 0.061]]  # a stabilising case-A gain of the robot


def test_robot_points_start_at_the_guess_and_stay_in_the_ranges() -> None:
    """The first point is [inputs.robot]; the others are drawn inside [ranges], alternating the G readings."""
    pts = sweeps.robot_points(5, seed=3)
    rb, rng = DATA["inputs"]["robot"], DATA["ranges"]
    assert all(pts[0][k] == pytest.approx(float(rb[k])) for k in ("M", "I_v", "I_w", "r", "l"))
    for p in pts[1:]:
        for k in ("M", "I_v", "I_w", "r", "l"):
            assert float(rng[k]["low"]) <= p[k] <= float(rng[k]["high"])
    assert {p["disturbance"] for p in pts} == set(rng["disturbance"]["values"])
    assert sweeps.robot_points(5, seed=3) == pts  # seeded


def test_robot_points_name_a_missing_range(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A guessed robot parameter without a plausible range is a ValueError naming it."""
    text = (FAN / "published.toml").read_text(encoding="utf-8").replace("[ranges.I_w]", "[ranges.I_w_removed]")
    (tmp_path / "published.toml").write_text(text, encoding="utf-8")
    monkeypatch.setattr(sweeps, "HERE", tmp_path)
    with pytest.raises(ValueError, match=r"\[ranges.I_w\]"):
        sweeps.robot_points(2, seed=0)


def _point(q: float) -> dict:
    return sweeps.noise_point({"q": q, "disturbance": "acceleration", "K": K0, "horizon": 300.0}, 0)


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., Sec. 5 (convergence region)", claims=["noise-convergence-region", "region-attribution"])
def test_noise_point_is_the_fixed_point_of_the_second_moment_recursion() -> None:
    """The stationary disagreement solves S = eta E[Psi_1 S Psi_1'] + (1-eta) Psi_2 S Psi_2' + Q (iterated directly)."""
    from consensus_verify.sim.networked import discrete_noise_covariance
    from consensus_verify.synthesis.sampled_hinf import SampledConsensusProblem

    out = _point(1e-5)
    assert out["region"] and out["ms_radius"] < 1
    plant = sweeps.differential_drive_robot(
        **{k: float(DATA["inputs"]["robot"][k]) for k in ("M", "I_v", "I_w", "r", "l", "k")},
        c=sweeps.friction_for_yaw_damping(float(DATA["inputs"]["robot"]["yaw_damping_b"]),
                                          **{k: float(DATA["inputs"]["robot"][k]) for k in ("M", "I_v", "I_w", "r", "l")}),
        disturbance="acceleration")
    prob = SampledConsensusProblem.create(plant.A, plant.B, plant.C, plant.G, 5.0, sweeps.T, (0.0, sweeps.T), 0.9, case="A")
    modes = [prob.modes(np.asarray(K0), float(t)) for t in sweeps._delay_levels(prob)]
    Wd = discrete_noise_covariance(plant.A, plant.G, 1e-5, sweeps.T)
    Q = np.zeros((5, 5))
    Q[:3, :3] = 2 * Wd
    S = np.zeros((5, 5))
    for _ in range(3000):
        S = 0.9 * np.mean([m.psi1 @ S @ m.psi1.T for m in modes], axis=0) + 0.1 * modes[0].psi2 @ S @ modes[0].psi2.T + Q
    rms = np.sqrt(np.diag(S)[:3])
    assert np.allclose(out["disagreement_rms"], rms, rtol=1e-8)


@pytest.mark.paper("fan")
@pytest.mark.guards("Fan et al., Sec. 5 (convergence region)", claims=["region-attribution"])
def test_noise_region_scales_with_the_square_root_of_q() -> None:
    """The region is set by the noise intensity: rms disagreement and azimuth walk scale with sqrt(q)."""
    a, b = _point(1e-6), _point(4e-6)
    assert np.allclose(np.asarray(b["disagreement_rms"]) / np.asarray(a["disagreement_rms"]), 2.0, rtol=1e-9)
    assert b["theta_std_at_horizon"] / a["theta_std_at_horizon"] == pytest.approx(2.0, rel=1e-9)
    # the rounding probability falls as the walk grows; q -> 0 gives 1 (std 0 is handled)
    assert _point(1e-4)["p_round"] < a["p_round"] <= 1.0
    assert math.isfinite(a["p_round"])
