"""The solver-free certificate of the sampled H-infinity synthesis (synthesis.sampled_hinf.certify).

Fast, solver-free cases on the single-integrator reproducer of tests/test_synthesis_refinement.py
(lambda = 1, T = 0.5, tau in [0.1, 0.45], eta = 0.6; N = 2): the ADS pair K = 0.75,
P = 100 R diag(1, e^2.25) R^T at alpha = (1.55, 0.595), gamma = 1e3, and a mean-square pair built
here by hand: for the same K, P solves the Stein equation
``eta Psi1^T P Psi1 + (1 - eta) Psi2^T P Psi2 - alpha^-2 P = -100 I`` at the middle delay
(a linear system, numpy), which makes the mean-square inequality hold with a margin at
alpha_ms = 1.02 (gamma = 1e3 makes the disturbance blocks small).  Every margin is compared with
the same inequality assembled here from the closed-loop maps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from consensus_verify.synthesis.sampled_hinf import (
    SampledConsensusProblem,
    certify,
    input_normalisation,
)

K = np.array([[0.75]])
ALPHA = (1.55, 0.595)
GAMMA = 1e3
A_MS = 1.02


@pytest.fixture(scope="module")
def problem() -> SampledConsensusProblem:
    return SampledConsensusProblem.create(
        [[0.0]], [[1.0]], [[1.0]], [[1.0]], 1.0, 0.5, (0.1, 0.45), 0.6, case="A"
    )


def _ads_P() -> np.ndarray:
    th = 0.9424778
    R = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    return 100 * R @ np.diag([1.0, math.exp(2.25)]) @ R.T


def _ms_P(problem: SampledConsensusProblem) -> np.ndarray:
    """The Stein solution of the module docstring (vec(A^T P B) = (B^T (x) A^T) vec P)."""
    md = problem.modes(K, 0.275)
    e = problem.eta
    L = (
        e * np.kron(md.psi1.T, md.psi1.T)
        + (1 - e) * np.kron(md.psi2.T, md.psi2.T)
        - A_MS**-2 * np.eye(4)
    )
    P = np.linalg.solve(L, -100.0 * np.eye(2).ravel()).reshape(2, 2)
    return (P + P.T) / 2


def _lmax(M: np.ndarray) -> float:
    return float(np.linalg.eigvalsh((M + M.T) / 2)[-1])


def _normalised(problem: SampledConsensusProblem, P: np.ndarray, s: float | None = None):
    """certify's normalisation (its docstring): W_c congruence, divided by T ||P_hat||."""
    _, Wc = input_normalisation(problem)
    Wi = np.linalg.inv(Wc)
    Ph = Wi.T @ P @ Wi
    Ph = (Ph + Ph.T) / 2
    scale = float(np.linalg.norm(Ph, 2)) * problem.T
    return Wc, Wi, Ph / scale, (problem.T if s is None else s) / scale, Ph


def _e1(
    psis: list[tuple[float, np.ndarray]],
    Gt: np.ndarray,
    Ct: np.ndarray,
    P: np.ndarray,
    a: float,
    g: float,
    s: float,
) -> np.ndarray:
    """sum_i w_i [Psi_i, Gt]^T P [Psi_i, Gt] - diag(a P - s Ct^T Ct, s g^2 I), written out."""
    N, q = P.shape[0], Gt.shape[1]
    out = -np.block(
        [[a * P - s * Ct.T @ Ct, np.zeros((N, q))], [np.zeros((q, N)), s * g**2 * np.eye(q)]]
    )
    for w, Psi in psis:
        M = np.hstack([Psi, Gt])
        out = out + w * M.T @ P @ M
    return out


def _margins(cert: object) -> dict[str, float]:
    return {c.name: c.margin for c in cert.checks}  # type: ignore[attr-defined]


def test_ads_margins_are_the_independent_ones(problem: SampledConsensusProblem) -> None:
    """ADS: P > 0 (lambda_min / lambda_max of P_hat), S1 at every grid delay and S2 (lost event,
    rate alpha_2) are the (E.1) margins assembled here; eq. (16) and ||F|| <= 1 as scalars."""
    P = _ads_P()
    cert = certify(problem, K, P, GAMMA, *ALPHA, n_grid=5)
    m = _margins(cert)
    Wc, Wi, Pn, sn, Ph = _normalised(problem, P)
    ev = np.linalg.eigvalsh(Ph)
    assert m["P > 0"] == pytest.approx(ev[0] / ev[-1], rel=1e-12)
    # eigvalsh on 3x3 O(1) matrices: round-off ~1e-15; 1e-12 still tells any wrong block apart
    for t in problem.tau_grid(5):
        md = problem.modes(K, t)
        Gt, Ct = Wc @ md.Gtil, md.Ctil @ Wi
        want = -_lmax(_e1([(1.0, Wc @ md.psi1 @ Wi)], Gt, Ct, Pn, ALPHA[0] ** -2, GAMMA, sn))
        assert m[f"S1 dissipation (E.1), tau'={t:.6g}"] == pytest.approx(want, abs=1e-12)
    want2 = -_lmax(_e1([(1.0, Wc @ md.psi2 @ Wi)], Gt, Ct, Pn, ALPHA[1] ** -2, GAMMA, sn))
    assert m["S2 dissipation (E.1)"] == pytest.approx(want2, abs=1e-12)
    assert len(m) == 1 + 5 + 1 + 1 and cert.valid
    sc = {n: (v, t, ok) for n, v, t, ok in cert.scalars}
    assert sc["alpha_1^eta alpha_2^(1-eta) (eq. (16))"] == pytest.approx(
        (1.55**0.6 * 0.595**0.4, 1.0, True)
    )
    v, thr, ok = sc["max ||F(tau)|| on the grid"]
    assert v <= 1.0 + 1e-12 and thr == 1.0 + 1e-9 and ok


def test_ms_margins_are_the_independent_ones(problem: SampledConsensusProblem) -> None:
    """MS: one inequality per delay with both events weighted eta, 1 - eta and a = alpha_ms^-2;
    its margins are those assembled here; the rate condition is alpha_ms > 1."""
    P = _ms_P(problem)
    cert = certify(problem, K, P, GAMMA, A_MS, None, mode="MS", n_grid=4)
    m = _margins(cert)
    Wc, Wi, Pn, sn, _ = _normalised(problem, P)
    e = problem.eta
    for t in problem.tau_grid(4):
        md = problem.modes(K, t)
        Gt, Ct = Wc @ md.Gtil, md.Ctil @ Wi
        want = -_lmax(
            _e1(
                [(e, Wc @ md.psi1 @ Wi), (1 - e, Wc @ md.psi2 @ Wi)],
                Gt,
                Ct,
                Pn,
                A_MS**-2,
                GAMMA,
                sn,
            )
        )
        assert m[f"mean-square dissipation, tau'={t:.6g}"] == pytest.approx(want, abs=1e-12)
        assert want > 1e-3  # the hand-made pair holds with room
    assert not any(n.startswith(("S1", "S2")) for n in m)
    rob = next(
        n for n in m if n.startswith("mean-square robust over all F^T F <= I (Petersen, eps=")
    )
    assert m[rob] > 0 and cert.valid
    sc = {n: (v, t, ok) for n, v, t, ok in cert.scalars}
    assert sc["mean-square rate alpha_ms"] == (A_MS, 1.0, True)
    for a, ok in ((1 + 1e-9, True), (1 - 1e-9, False)):  # alpha_ms at its boundary 1
        c = certify(problem, K, P, GAMMA, a, None, mode="MS", n_grid=3)
        assert all(x.passed for x in c.checks) and c.valid is ok


def _robust(cert: object) -> float:
    return next(c.margin for c in cert.checks if "Petersen" in c.name)  # type: ignore[attr-defined]


@pytest.mark.parametrize("mode", ["ADS", "MS"])
def test_petersen_multiplier_is_the_best_one(problem: SampledConsensusProblem, mode: str) -> None:
    """The robust margin at the searched epsilon is the largest over epsilon (a convex scalar
    problem): no epsilon of a fine log grid around it does better (beyond the search's 1e-6
    resolution in log eps: a second-order 1e-10 relative), and far-off multipliers do worse."""
    if mode == "ADS":
        args: tuple = (K, _ads_P(), GAMMA, *ALPHA)
    else:
        args = (K, _ms_P(problem), GAMMA, A_MS, None)
    best = certify(problem, *args, mode=mode, n_grid=3)
    eps = float(
        next(c.name for c in best.checks if "Petersen" in c.name).split("eps=")[1].rstrip(")")
    )
    rb = _robust(best)
    grid = eps * np.exp(np.linspace(-0.05, 0.05, 11))
    others = [_robust(certify(problem, *args, mode=mode, n_grid=3, epsilon=float(e))) for e in grid]
    assert max(others) <= rb + 1e-9 * abs(rb)
    assert _robust(
        certify(problem, *args, mode=mode, n_grid=3, epsilon=eps * 10)
    ) < rb - 1e-4 * abs(rb)
    assert _robust(
        certify(problem, *args, mode=mode, n_grid=3, epsilon=eps / 10)
    ) < rb - 1e-4 * abs(rb)


@pytest.mark.parametrize("mode", ["ADS", "MS"])
def test_certificate_is_proved_with_verified_margins_near_the_float_ones(
    problem: SampledConsensusProblem, mode: str
) -> None:
    """The rigorous layer receives certify's data (the same P, supply scale, delays, epsilon,
    normalisation): every item is proved, and each verified margin is within 1e-8 below the float
    one (interval enclosures of O(1) matrices: widths ~1e-13)."""
    if mode == "ADS":
        cert = certify(problem, K, _ads_P(), GAMMA, *ALPHA, n_grid=3)
    else:
        cert = certify(problem, K, _ms_P(problem), GAMMA, A_MS, None, mode="MS", n_grid=3)
    assert cert.valid and cert.proved, cert.unproved()
    for item in cert.as_record()["inequalities"]:
        if item["kind"] == "matrix":
            assert (
                item["float_margin"] - 1e-8
                <= item["verified_margin"]
                <= item["float_margin"] + 1e-15
            )
    # and a supply scale other than T is passed on too (float and verified margins still agree)
    s = certify(problem, K, _ads_P() * 2.0, GAMMA, *ALPHA, n_grid=3, supply_scale=2 * problem.T)
    assert s.valid and s.proved
    assert [c.margin for c in s.checks] == pytest.approx(
        [c.margin for c in certify(problem, K, _ads_P(), GAMMA, *ALPHA, n_grid=3).checks], rel=1e-9
    )


def test_certify_refusals_name_the_argument(problem: SampledConsensusProblem) -> None:
    """Bad input is refused before any check, the message naming the argument."""
    P = _ads_P()
    with pytest.raises(ValueError, match="mode must be 'ADS' or 'MS', got 'XX'"):
        certify(problem, K, P, GAMMA, *ALPHA, mode="XX")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="alpha_2 is required for mode='ADS'"):
        certify(problem, K, P, GAMMA, ALPHA[0])
    with pytest.raises(
        ValueError, match=r"mode='MS' has one rate \(alpha_1 = alpha_ms\); pass alpha_2=None"
    ):
        certify(problem, K, P, GAMMA, *ALPHA, mode="MS")
    for bad, name in (
        ((K, P, -1.0, *ALPHA), "gamma"),
        ((K, P, GAMMA, 0.0, ALPHA[1]), "alpha_1"),
        ((K, P, GAMMA, ALPHA[0], -0.5), "alpha_2"),
    ):
        with pytest.raises(ValueError, match=f"^{name} must be"):
            certify(problem, *bad)
    with pytest.raises(ValueError, match="^supply_scale must be"):
        certify(problem, K, P, GAMMA, *ALPHA, supply_scale=0.0)
    with pytest.raises(ValueError, match="^epsilon must be"):
        certify(problem, K, P, GAMMA, *ALPHA, epsilon=-1.0)
    with pytest.raises(ValueError, match="K must have 1 columns"):
        certify(problem, [[0.75, 0.0]], P, GAMMA, *ALPHA)
    with pytest.raises(ValueError, match="P must be 2x2"):
        certify(problem, K, np.eye(3), GAMMA, *ALPHA)
    with pytest.raises(ValueError, match="n_grid must be >= 2"):
        certify(problem, K, P, GAMMA, *ALPHA, n_grid=1)
