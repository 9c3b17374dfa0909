"""Properties of consensus_verify.graphs on generated digraphs and on the two papers' graphs.

Exact integer arithmetic (Bareiss determinants, Faddeev-LeVerrier characteristic
polynomials over the rationals) is used wherever a statement is about exact
algebra, so that no tolerance can hide a wrong answer; floating-point statements
carry a tolerance justified next to it.
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp
from hypothesis import example, given, settings
from hypothesis import strategies as st

from consensus_verify import graphs
from consensus_verify.testing.strategies import digraphs

EPS = float(np.finfo(float).eps)

#: Fan et al., simulation example: 5 agents on the complete digraph.
FAN_K5 = np.ones((5, 5)) - np.eye(5)
#: Arsal et al. (2024), Fig. 1 candidate G* from the reconstruction notes (section b).
ARSAL_A_STAR = np.array(
    [
        [0, 0, 0, 0, 0, 1],
        [1, 0, 1, 0, 0, 1],
        [0, 0, 0, 1, 0, 0],
        [0, 0, 0, 0, 1, 1],
        [0, 1, 0, 1, 0, 0],
        [1, 1, 0, 1, 1, 0],
    ],
    dtype=float,
)
PAPER_GRAPHS = [FAN_K5, ARSAL_A_STAR]

strong = digraphs(2, 6, kind="strongly_connected", weighted=True)
strong_01 = digraphs(2, 6, kind="strongly_connected")
any_graph = digraphs(1, 6, kind="any", weighted=True)
rooted = digraphs(2, 6, kind="rooted", weighted=True)
undirected = digraphs(2, 6, kind="undirected", weighted=True)


# ------------------------------------------------------------------------------------------
# exact helpers (independent of the library)
# ------------------------------------------------------------------------------------------


def exact_det(mat: np.ndarray) -> int:
    """Determinant of an integer matrix by fraction-free Bareiss elimination (exact)."""
    a = [[int(round(x)) for x in row] for row in np.asarray(mat)]
    n = len(a)
    if n == 0:
        return 1
    sign, prev = 1, 1
    for k in range(n - 1):
        if a[k][k] == 0:
            swap = next((i for i in range(k + 1, n) if a[i][k] != 0), None)
            if swap is None:
                return 0
            a[k], a[swap] = a[swap], a[k]
            sign = -sign
        for i in range(k + 1, n):
            for j in range(k + 1, n):
                a[i][j] = (a[i][j] * a[k][k] - a[i][k] * a[k][j]) // prev
        prev = a[k][k]
    return sign * a[n - 1][n - 1]


def exact_charpoly(mat: np.ndarray) -> list[Fraction]:
    """Coefficients ``[1, c_1, ..., c_n]`` of ``det(t I - M)`` (Faddeev-LeVerrier over Q)."""
    a = [[Fraction(int(round(x))) for x in row] for row in np.asarray(mat)]
    n = len(a)
    coeffs = [Fraction(1)]
    m = [[Fraction(0)] * n for _ in range(n)]  # M_0 = 0
    for k in range(1, n + 1):
        # M_k = A M_{k-1} + c_{k-1} I ;  c_k = -tr(A M_k) / k
        am = [[sum(a[i][t] * m[t][j] for t in range(n)) for j in range(n)] for i in range(n)]
        m = [[am[i][j] + (coeffs[-1] if i == j else 0) for j in range(n)] for i in range(n)]
        am = [[sum(a[i][t] * m[t][j] for t in range(n)) for j in range(n)] for i in range(n)]
        coeffs.append(-sum(am[i][i] for i in range(n)) / k)
    return coeffs


def principal_minors(L: np.ndarray) -> np.ndarray:
    """``det L_[ii]`` (row and column i deleted) for every i, exactly (matrix-tree theorem)."""
    n = L.shape[0]
    return np.array(
        [exact_det(np.delete(np.delete(L, i, 0), i, 1)) for i in range(n)], dtype=object
    )


def elsner_tol(L: np.ndarray) -> float:
    """Eigenvalue error bound for LAPACK's nonsymmetric eigensolver on ``L``.

    The QR algorithm is backward stable: computed eigenvalues are exact for
    ``L + E`` with ``||E||_2 <= delta = 4 n eps ||L||_F``. Elsner's theorem (Bhatia,
    Matrix Analysis, Thm VIII.1.5) bounds the spectral variation by
    ``(||L|| + ||L + E||)^(1 - 1/n) delta^(1/n)``; the n-th root is what a
    defective (Jordan) eigenvalue really costs, so this is not loose by choice.
    """
    n = L.shape[0]
    delta = 4 * n * EPS * max(np.linalg.norm(L), 1.0)
    nrm = np.linalg.norm(L, 2)
    return float((2 * nrm + delta) ** (1 - 1 / n) * delta ** (1 / n))


# ------------------------------------------------------------------------------------------
# Laplacian and spectrum
# ------------------------------------------------------------------------------------------


@pytest.mark.properties
@given(any_graph)
@example(FAN_K5)
@example(ARSAL_A_STAR)
def test_laplacian_rows_sum_to_zero(adj: np.ndarray) -> None:
    """L 1 = 0 exactly, with l_ii = sum_j a_ij and l_ij = -a_ij (integer weights: exact)."""
    L = graphs.laplacian(adj)
    assert np.array_equal(L @ np.ones(len(adj)), np.zeros(len(adj)))
    assert np.array_equal(np.diag(L), adj.sum(axis=1))
    off = ~np.eye(len(adj), dtype=bool)
    assert np.array_equal(L[off], -adj[off])


@pytest.mark.properties
@given(any_graph)
@example(FAN_K5)
@example(ARSAL_A_STAR)
def test_eigenvalues_in_gershgorin_disc(adj: np.ndarray) -> None:
    """Every eigenvalue of L lies in the disc |z - d_max| <= d_max, so Re(lambda) >= 0."""
    L = graphs.laplacian(adj)
    d_max = float(np.max(np.diag(L)))
    lam = np.linalg.eigvals(L)
    tol = elsner_tol(L)
    assert np.all(np.abs(lam - d_max) <= d_max + tol)
    assert np.all(lam.real >= -tol)


@pytest.mark.properties
@given(any_graph)
@example(FAN_K5)
@example(ARSAL_A_STAR)
def test_zero_is_simple_iff_spanning_tree(adj: np.ndarray) -> None:
    """0 is a simple eigenvalue of L iff the graph has a directed spanning tree.

    Exact: det(tI - L) = t^n + c_1 t^(n-1) + ... + c_{n-1} t (c_n = det L = 0); 0 is
    simple iff c_{n-1} = (-1)^(n-1) sum_i det L_[ii] != 0, and by the directed
    matrix-tree theorem that sum counts (weighted) spanning trees.
    """
    L = graphs.laplacian(adj)
    n = len(adj)
    coeffs = exact_charpoly(L)
    assert coeffs[n] == 0
    assert coeffs[n - 1] == (-1) ** (n - 1) * sum(principal_minors(L))
    assert (coeffs[n - 1] != 0) == graphs.has_spanning_tree(adj)


def test_sparse_explicit_zeros_are_not_edges() -> None:
    """A stored 0 in a sparse adjacency is no edge: a 2-node graph with a(1,0) = 0 stored."""
    adj = sp.csr_array((np.array([1.0, 0.0]), (np.array([0, 1]), np.array([1, 0]))), shape=(2, 2))
    assert not graphs.is_strongly_connected(adj)
    assert graphs.has_spanning_tree(adj)
    assert not graphs.has_spanning_tree(
        sp.csr_array((np.zeros(2), (np.array([0, 1]), np.array([1, 0]))), shape=(2, 2))
    )


def test_arsal_candidate_has_a_defective_eigenvalue() -> None:
    """L(G*) has eigenvalue 2 twice (algebraically) but rank(L - 2I) = 5: a Jordan block.

    The notes list eig(L) = {0, 0.8851, 2, 2, 3.2541, 4.8608} "all real", which is
    true, but the double 2 is defective, so L (and Lbar) are not diagonalisable.
    Exact: (t - 2)^2 divides det(tI - L), and a 5x5 minor of L - 2I is nonzero.
    """
    L = graphs.laplacian(ARSAL_A_STAR)
    c = exact_charpoly(L)
    p = np.polynomial.Polynomial([float(x) for x in c[::-1]])
    assert p(2.0) == 0 and p.deriv()(2.0) == 0 and p.deriv(2)(2.0) != 0
    minors = [
        exact_det(np.delete(np.delete(L - 2 * np.eye(6), i, 0), j, 1))
        for i in range(6)
        for j in range(6)
    ]
    assert any(m != 0 for m in minors)


def test_spanning_tree_examples() -> None:
    """An out-star has a spanning tree, an in-star with two leaves and a disjoint union do not."""
    out_star = np.array([[0, 0, 0], [1, 0, 0], [1, 0, 0]])
    in_star = out_star.T
    two_parts = np.zeros((4, 4))
    two_parts[0, 1] = two_parts[1, 0] = two_parts[2, 3] = two_parts[3, 2] = 1
    assert graphs.has_spanning_tree(out_star)
    assert not graphs.is_strongly_connected(out_star)
    assert not graphs.has_spanning_tree(in_star)
    assert not graphs.has_spanning_tree(two_parts)
    assert graphs.has_spanning_tree(np.zeros((1, 1)))


@pytest.mark.properties
@given(any_graph)
def test_strong_connectivity_matches_reachability(adj: np.ndarray) -> None:
    """is_strongly_connected agrees with reachability from the transitive closure (I + A)^(n-1)."""
    n = len(adj)
    reach = np.linalg.matrix_power(np.eye(n) + (adj > 0), max(n - 1, 1)) > 0
    assert graphs.is_strongly_connected(adj) == bool(reach.all())
    assert graphs.is_strongly_connected(sp.csr_array(adj)) == bool(reach.all())
    # spanning tree: some root reaches everyone along j -> i, i.e. a column of reach^T ... all
    # (reach[i, j]: path from i to j in "i receives from j" orientation = information j -> i)
    assert graphs.has_spanning_tree(adj) == bool(reach.all(axis=0).any())
    assert graphs.has_spanning_tree(sp.csr_array(adj)) == bool(reach.all(axis=0).any())


# ------------------------------------------------------------------------------------------
# left null vector
# ------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(strong)
@example(FAN_K5)
@example(ARSAL_A_STAR)
def test_zeta_positive_and_unique_for_strongly_connected(adj: np.ndarray) -> None:
    """Strongly connected: zeta > 0 and unique, zeta_i proportional to det L_[ii] (matrix-tree)."""
    L = graphs.laplacian(adj)
    minors = principal_minors(L).astype(float)
    assert np.all(minors > 0)
    expected = minors / minors.sum()
    zeta = graphs.left_null_vector(L, "sum")
    # forward error of an LU solve of an M-matrix system: ~ n eps cond; cond <= 1e4 for
    # n <= 6 and weights 1..5, so 1e-10 leaves a wide margin and still catches any slip
    np.testing.assert_allclose(zeta, expected, rtol=1e-10)
    assert np.all(zeta > 0)
    # unique: rank n - 1 (exact via c_{n-1} != 0 in the test above); numerically also:
    sv = np.linalg.svd(L, compute_uv=False)
    assert sv[-2] > 1e-8 * sv[0]


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(rooted)
def test_zeta_not_positive_for_rooted_graphs(adj: np.ndarray) -> None:
    """Rooted but not strongly connected: the (unique) left null vector has zeros, so it raises."""
    L = graphs.laplacian(adj)
    minors = principal_minors(L)
    assert any(m == 0 for m in minors) and any(m != 0 for m in minors)
    with pytest.raises(ValueError, match="not strongly connected"):
        graphs.left_null_vector(L)


@pytest.mark.properties
@given(strong, st.sampled_from(["sum", "max", "l2"]))
def test_zeta_normalisations(adj: np.ndarray, norm: str) -> None:
    """zeta^T L = 0 with the requested scale: sum 1, max 1 or unit Euclidean norm."""
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, norm)  # type: ignore[arg-type]
    scale = {"sum": zeta.sum(), "max": zeta.max(), "l2": np.linalg.norm(zeta)}[norm]
    assert scale == pytest.approx(1.0, rel=4 * EPS * len(adj))
    assert np.max(np.abs(zeta @ L)) <= 1e-12 * np.abs(L).sum()


def test_left_null_vector_of_g_star_matches_scipy_null_space() -> None:
    """zeta of G* (unit 2-norm, positive) equals scipy's null space of L^T, normalised the same way."""
    L = graphs.laplacian(ARSAL_A_STAR)
    zeta = graphs.left_null_vector(L, "l2")
    ref = sla.null_space(L.T)
    assert ref.shape[1] == 1  # strongly connected: a one-dimensional left kernel
    ref = ref[:, 0] / np.linalg.norm(ref[:, 0]) * np.sign(ref[:, 0].sum())
    np.testing.assert_allclose(zeta, ref, rtol=1e-12)
    assert np.all(zeta > 0)


# ------------------------------------------------------------------------------------------
# reduced Laplacian (Fan et al.)
# ------------------------------------------------------------------------------------------


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(digraphs(2, 6, kind="any", weighted=True))
@example(FAN_K5)
@example(ARSAL_A_STAR)
def test_reduction_identity(adj: np.ndarray) -> None:
    """M L = Lbar M with M = [-1, I] (Fan et al., eq. (4-1)/(5)); exact for integer weights."""
    L = graphs.laplacian(adj)
    n = len(adj)
    M = graphs.reduction_matrix(n)
    Lbar = graphs.reduced_laplacian(L)
    assert np.array_equal(M @ L, Lbar @ M)
    # entries as printed: Lbar_ii = sum_k a_ik + a_1i, Lbar_ij = a_1j - a_ij (i, j = 2..n)
    for i in range(1, n):
        for j in range(1, n):
            want = adj[i].sum() + adj[0, i] if i == j else adj[0, j] - adj[i, j]
            assert Lbar[i - 1, j - 1] == want


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(digraphs(2, 6, kind="any", weighted=True))
@example(FAN_K5)
@example(ARSAL_A_STAR)
def test_reduced_spectrum_is_spectrum_minus_one_zero(adj: np.ndarray) -> None:
    """spec(L) = {0} U spec(Lbar): det(tI - L) = t det(tI - Lbar), exactly.

    Compared as characteristic polynomials over the rationals, because matching
    eigenvalue multisets numerically fails honestly on defective eigenvalues.
    """
    L = graphs.laplacian(adj)
    Lbar = graphs.reduced_laplacian(L)
    assert exact_charpoly(L) == exact_charpoly(Lbar) + [Fraction(0)]


@pytest.mark.properties
@pytest.mark.paper("fan")
@given(digraphs(2, 6, kind="strongly_connected", weighted=True))
@example(FAN_K5)
def test_reduced_spectrum_numerically(adj: np.ndarray) -> None:
    """Eigenvalues of Lbar match those of L minus one zero, within Elsner's perturbation bound."""
    L = graphs.laplacian(adj)
    lam = np.linalg.eigvals(L)
    mu = np.linalg.eigvals(graphs.reduced_laplacian(L))
    tol = 2 * max(elsner_tol(L), elsner_tol(graphs.reduced_laplacian(L)))
    rest = list(lam)
    rest.pop(int(np.argmin(np.abs(lam))))
    for m in mu:  # greedy matching; each eigenvalue of Lbar consumes one of L
        k = int(np.argmin(np.abs(np.array(rest) - m)))
        assert abs(rest[k] - m) <= tol
        rest.pop(k)


@pytest.mark.paper("fan")
@pytest.mark.parametrize("n", [2, 3, 5, 8])
def test_complete_digraph_reduced_laplacian(n: int) -> None:
    """Complete digraph: Lbar = n I_{n-1}, so lambda_2 = ... = lambda_n = n (Fan: n = 5, lambda = 5)."""
    L = graphs.laplacian(np.ones((n, n)) - np.eye(n))
    assert np.array_equal(graphs.reduced_laplacian(L), n * np.eye(n - 1))


# ------------------------------------------------------------------------------------------
# algebraic connectivity (Yu et al. 2010) and the Arsal et al. proof steps
# ------------------------------------------------------------------------------------------


def _lhat(L: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    xl = np.diag(zeta) @ L
    return 0.5 * (xl + xl.T)


#: a(L) from different eigen-solvers agree to round-off: eigh's error is ~ n eps ||M|| for
#: matrices of norm <= 60 here (weights <= 5, n <= 6), so 1e-9 relative to max(1, ||L||).
AL_TOL = 1e-9


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(strong)
@example(FAN_K5)
@example(ARSAL_A_STAR)
def test_algebraic_connectivity_positive_and_equal_to_generalised_eigenvalue(
    adj: np.ndarray,
) -> None:
    """a(L) > 0 and equals the 2nd generalised eigenvalue of (Lhat, Xi) (Arsal et al., Lemma 1)."""
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, "l2")
    a = graphs.algebraic_connectivity(L, zeta)
    scale = max(1.0, np.linalg.norm(L, 2))
    assert a > 1e3 * AL_TOL * scale
    lam = sla.eigh(_lhat(L, zeta), np.diag(zeta), eigvals_only=True)
    assert abs(lam[0]) <= AL_TOL * scale  # the generalised eigenvalue 0 (eigenvector 1)
    assert a == pytest.approx(lam[1], abs=AL_TOL * scale)
    d = np.diag(1 / np.sqrt(zeta))
    assert a == pytest.approx(np.linalg.eigvalsh(d @ _lhat(L, zeta) @ d)[1], abs=AL_TOL * scale)
    assert a == pytest.approx(graphs.wu_a3(L), abs=AL_TOL * scale)  # Wu's a_3, another route


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(strong, st.lists(st.floats(-10, 10), min_size=6, max_size=6))
@example(ARSAL_A_STAR, [1.0, -1.0, 0.0, 2.0, 0.5, -3.0])
def test_rayleigh_quotient_never_beats_a(adj: np.ndarray, raw: list[float]) -> None:
    """For every x != 0 with x^T zeta = 0: x^T Lhat x >= a(L) x^T Xi x (the restricted minimum)."""
    L = graphs.laplacian(adj)
    n = len(adj)
    zeta = graphs.left_null_vector(L, "sum")
    x = np.array(raw[:n])
    x = x - zeta * (zeta @ x) / (zeta @ zeta)
    if np.linalg.norm(x) < 1e-6:  # the draw projected to (nearly) zero: nothing to check
        x = np.eye(n)[0] - zeta * zeta[0] / (zeta @ zeta)
    a = graphs.algebraic_connectivity(L, zeta)
    num, den = x @ _lhat(L, zeta) @ x, x @ np.diag(zeta) @ x
    # both quadratic forms are computed to ~ n eps ||.|| ||x||^2
    assert num >= a * den - 1e-10 * max(1.0, np.linalg.norm(L, 2)) * (x @ x)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(undirected)
def test_undirected_a_equals_fiedler_value(adj: np.ndarray) -> None:
    """Undirected: zeta = c 1, Lhat = c L, Xi = c I, so a(L) = lambda_2(L) for every scale c.

    Wu's a_1 and lambda_2((L+L^T)/2) coincide with it; lambda_2(Lhat) = c lambda_2(L)
    carries the scale (c = 1/sqrt(n) for the l2 normalisation).
    """
    L = graphs.laplacian(adj)
    n = len(adj)
    fiedler = np.linalg.eigvalsh(L)[1]
    tol = AL_TOL * max(1.0, np.linalg.norm(L, 2))
    for norm, c in [("sum", 1 / n), ("max", 1.0), ("l2", 1 / np.sqrt(n))]:
        zeta = graphs.left_null_vector(L, norm)  # type: ignore[arg-type]
        np.testing.assert_allclose(zeta, c * np.ones(n), rtol=1e-12)
        assert graphs.algebraic_connectivity(L, zeta) == pytest.approx(fiedler, abs=tol)
    assert graphs.wu_algebraic_connectivity(L) == pytest.approx(fiedler, abs=tol)
    assert graphs.symmetric_part_lambda2(L) == pytest.approx(fiedler, abs=tol)
    assert graphs.lhat_lambda2(L, "l2") == pytest.approx(fiedler / np.sqrt(n), abs=tol)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(strong, st.data())
@example(ARSAL_A_STAR, None)
def test_invariance_under_relabelling(adj: np.ndarray, data: st.DataObject | None) -> None:
    """Relabelling nodes by P: zeta(P L P^T) = P zeta(L) and a(P L P^T) = a(L)."""
    n = len(adj)
    perm = np.arange(n)[::-1] if data is None else np.array(data.draw(st.permutations(range(n))))
    P = np.eye(n)[perm]
    L = graphs.laplacian(adj)
    Lp = graphs.laplacian(P @ adj @ P.T)
    zeta = graphs.left_null_vector(L)
    np.testing.assert_allclose(graphs.left_null_vector(Lp), P @ zeta, rtol=1e-10)
    tol = AL_TOL * max(1.0, np.linalg.norm(L, 2))
    assert graphs.algebraic_connectivity(Lp) == pytest.approx(
        graphs.algebraic_connectivity(L), abs=tol
    )
    assert graphs.wu_algebraic_connectivity(Lp) == pytest.approx(
        graphs.wu_algebraic_connectivity(L), abs=tol
    )


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(strong, st.sampled_from([0.01, 0.5, 3.0, 1e3]), st.sampled_from([0.2, 0.7, 1.5]))
@example(ARSAL_A_STAR, 12.0, 0.78)
def test_scaling_of_zeta(adj: np.ndarray, c: float, frac: float) -> None:
    """zeta -> c zeta: a(L) invariant; mu_bound -> mu_bound/c; kappa(mu/c, c zeta) = kappa(mu)/c."""
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, "l2")
    a = graphs.algebraic_connectivity(L, zeta)
    tol = AL_TOL * max(1.0, np.linalg.norm(L, 2))
    assert graphs.algebraic_connectivity(L, c * zeta) == pytest.approx(a, abs=tol)
    bound = graphs.mu_bound(L, zeta)
    assert graphs.mu_bound(L, c * zeta) == pytest.approx(bound / c, rel=1e-9)
    mu = frac * bound
    k1 = graphs.kappa(mu, L, zeta)
    assert graphs.kappa(mu / c, L, c * zeta) == pytest.approx(k1 / c, rel=1e-9, abs=1e-12)
    # kappa > 0 exactly below the bound, maximal at mu* = bound / 2
    assert (k1 > 0) == (frac < 1)
    k_star = graphs.kappa(graphs.kappa_optimal_mu(L, zeta), L, zeta)
    assert k_star >= k1
    assert k_star == pytest.approx(a**2 / (zeta.max() * np.linalg.norm(L, 2) ** 2), rel=1e-9)


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(strong, st.integers(1, 3), st.integers(0, 2**32 - 1))
@example(ARSAL_A_STAR, 2, 0)
def test_consensus_error_is_zeta_orthogonal(adj: np.ndarray, q: int, seed: int) -> None:
    """(zeta^T (x) I) s = 0 for s = -(L (x) I) x, any stacked state x (proof of Arsal Thm 1)."""
    L = graphs.laplacian(adj)
    n = len(adj)
    zeta = graphs.left_null_vector(L, "l2")
    x = np.random.default_rng(seed).normal(size=n * q)
    s = -np.kron(L, np.eye(q)) @ x
    lhs = np.kron(zeta[None, :], np.eye(q)) @ s
    # zeta^T L is ~ n eps ||L|| by construction; times ||x||
    assert np.max(np.abs(lhs)) <= 1e-12 * np.abs(L).sum() * max(1.0, np.abs(x).max())


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(strong, st.integers(1, 3), st.integers(0, 2**32 - 1))
@example(ARSAL_A_STAR, 2, 1)
def test_kronecker_connectivity_inequality(adj: np.ndarray, q: int, seed: int) -> None:
    """s^T (Lhat (x) Bhat) s >= a(L) s^T (Xi (x) Bhat) s when (zeta^T (x) I) s = 0, Bhat >= 0."""
    rng = np.random.default_rng(seed)
    L = graphs.laplacian(adj)
    n = len(adj)
    zeta = graphs.left_null_vector(L, "l2")
    a = graphs.algebraic_connectivity(L, zeta)
    R = rng.normal(size=(q, q))
    if q > 1:
        R[0] = 0.0  # make Bhat singular sometimes: semidefinite, not definite
    Bhat = R.T @ R
    s = rng.normal(size=n * q)
    Z = np.kron(zeta[None, :], np.eye(q))
    s = s - Z.T @ np.linalg.solve(Z @ Z.T, Z @ s)  # project onto (zeta^T (x) I) s = 0
    lhs = s @ np.kron(_lhat(L, zeta), Bhat) @ s
    rhs = a * (s @ np.kron(np.diag(zeta), Bhat) @ s)
    # round-off of the two quadratic forms: ~ n q eps ||L|| ||Bhat|| ||s||^2
    tol = 1e-10 * max(1.0, np.linalg.norm(L, 2)) * max(1.0, np.linalg.norm(Bhat, 2)) * (s @ s)
    assert lhs >= rhs - tol


@pytest.mark.properties
@pytest.mark.paper("arsal2024")
@given(strong)
@example(ARSAL_A_STAR)
def test_norm_bounds_chain(adj: np.ndarray) -> None:
    """Xi L L^T Xi <= ||L||^2 Xi^2 <= zeta_M ||L||^2 Xi (steps (37)-(38) of Arsal et al.)."""
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, "l2")
    X = np.diag(zeta)
    nrm2 = graphs.spectral_norm(L) ** 2
    first = X @ L @ L.T @ X
    second = nrm2 * X @ X
    third = zeta.max() * nrm2 * X
    # eigvalsh error ~ n eps ||M||; ||M|| <= ||L||^2 zeta_M^2 here
    tol = 10 * len(adj) * EPS * nrm2 * zeta.max() ** 2
    assert np.linalg.eigvalsh(first - second).max() <= tol
    assert np.linalg.eigvalsh(second - third).max() <= tol


def test_arsal_candidate_numbers_against_notes() -> None:
    """G*: the notes' a(L) = 0.83863 (Yu), a_1 = 0.79388 (Wu), ||L|| = 5.0823, bound 0.1113."""
    L = graphs.laplacian(ARSAL_A_STAR)
    zeta = graphs.left_null_vector(L, "l2")
    # the notes give 4-5 significant digits: compare at half a unit of the last one
    assert graphs.algebraic_connectivity(L, zeta) == pytest.approx(0.83863, abs=5e-6)
    assert graphs.wu_algebraic_connectivity(L) == pytest.approx(0.79388, abs=5e-6)
    assert graphs.spectral_norm(L) == pytest.approx(5.0823, abs=5e-5)
    assert graphs.mu_bound(L, zeta) == pytest.approx(0.1113, abs=5e-5)


def test_connectivity_definitions_registry() -> None:
    """Every registered definition has a reference and returns a finite number on G*."""
    assert set(graphs.CONNECTIVITY_DEFINITIONS) == set(graphs.CONNECTIVITY_REFERENCES)
    L = graphs.laplacian(ARSAL_A_STAR)
    values = {k: f(L) for k, f in graphs.CONNECTIVITY_DEFINITIONS.items()}
    assert all(np.isfinite(v) for v in values.values())
    assert values["yu2010"] == pytest.approx(values["wu2005_a3"], abs=1e-12 * 10)
    # Cauchy interlacing: lambda_1(S) <= a_1 <= lambda_2(S) for S = (L+L^T)/2 on 1-perp
    S = 0.5 * (L + L.T)
    lam = np.linalg.eigvalsh(S)
    assert lam[0] - 1e-12 <= values["wu2005_a1"] <= lam[1] + 1e-12


def test_directed_cycle_closed_form() -> None:
    """Directed n-cycle: zeta = 1, a(L) = Wu a_1 = 2 sin^2(pi/n) (Wu 2005's example)."""
    for n in [3, 4, 7, 12]:
        adj = np.roll(np.eye(n), 1, axis=1)
        L = graphs.laplacian(adj)
        np.testing.assert_allclose(graphs.left_null_vector(L, "max"), np.ones(n), rtol=1e-14)
        want = 2 * np.sin(np.pi / n) ** 2
        assert graphs.algebraic_connectivity(L) == pytest.approx(want, abs=1e-13)
        assert graphs.wu_algebraic_connectivity(L) == pytest.approx(want, abs=1e-13)


# ------------------------------------------------------------------------------------------
# sparse paths
# ------------------------------------------------------------------------------------------


def _random_strong_sparse(n: int, extra: int, seed: int) -> sp.csr_array:
    rng = np.random.default_rng(seed)
    perm = rng.permutation(n)
    r = np.r_[perm, rng.integers(0, n, extra)]
    c = np.r_[np.roll(perm, 1), rng.integers(0, n, extra)]
    keep = r != c
    w = rng.integers(1, 4, keep.sum()).astype(float)
    adj = sp.csr_array((w, (r[keep], c[keep])), shape=(n, n))
    adj.sum_duplicates()
    return adj


@pytest.mark.slow
def test_sparse_directed_cycle_10000() -> None:
    """10,000-node directed cycle (sparse): zeta = 1 and a(L) = 2 sin^2(pi/n) ~ 2e-7."""
    n = 10_000
    i = np.arange(n)
    adj = sp.csr_array((np.ones(n), (i, (i + 1) % n)), shape=(n, n))
    L = graphs.laplacian(adj)
    assert sp.issparse(L)
    assert graphs.is_strongly_connected(adj) and graphs.has_spanning_tree(adj)
    zeta = graphs.left_null_vector(L, "max")
    np.testing.assert_allclose(zeta, np.ones(n), rtol=1e-9)
    a = graphs.algebraic_connectivity(L, zeta)
    # absolute accuracy of a backward-stable (shift-invert) eigensolve: ~ sqrt(n) eps ||Lhat||
    # ~ 5e-14 here; 1e-12 absolute is 5e-6 of the value itself
    assert a == pytest.approx(2 * np.sin(np.pi / n) ** 2, abs=1e-12)
    assert graphs.wu_algebraic_connectivity(L) == pytest.approx(
        2 * np.sin(np.pi / n) ** 2, abs=1e-12
    )


@pytest.mark.slow
def test_sparse_undirected_ring_10000() -> None:
    """10,000-node undirected ring: a(L) = lambda_2 = 2 - 2 cos(2 pi / n)."""
    n = 10_000
    i = np.arange(n)
    adj = sp.csr_array(
        (np.ones(2 * n), (np.r_[i, i], np.r_[(i + 1) % n, (i - 1) % n])), shape=(n, n)
    )
    L = graphs.laplacian(adj)
    a = graphs.algebraic_connectivity(L)
    assert a == pytest.approx(2 - 2 * np.cos(2 * np.pi / n), abs=1e-12)


@pytest.mark.slow
def test_sparse_random_digraph_10000() -> None:
    """10,000-node random strongly connected digraph: zeta residual, a(L) <= Rayleigh quotients."""
    n = 10_000
    adj = _random_strong_sparse(n, 2 * n, seed=1)
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, "sum")
    assert np.all(zeta > 0)
    assert np.max(np.abs(L.T @ zeta)) <= 1e-9 * zeta.max() * np.abs(L).sum(axis=0).max()
    a = graphs.algebraic_connectivity(L, zeta)
    assert a > 0
    lhat = graphs.symmetrized_laplacian(L, zeta)
    rng = np.random.default_rng(2)
    for _ in range(5):  # a(L) is a minimum: random feasible directions never go below it
        x = rng.normal(size=n)
        x -= zeta * (zeta @ x) / (zeta @ zeta)
        assert x @ (lhat @ x) >= a * (x @ (zeta * x)) * (1 - 1e-9)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_dense_and_sparse_paths_agree(seed: int) -> None:
    """On 300-node graphs, zeta and a(L) agree between dense and every sparse method."""
    rng = np.random.default_rng(seed)
    n = 300
    if seed == 2:  # a thin graph: ring plus a few chords (small envelope, tiny a(L))
        i = np.arange(n)
        adj = sp.csr_array((np.ones(n), (i, (i + 1) % n)), shape=(n, n)).tolil()
        for _ in range(5):
            a_, b_ = rng.integers(0, n, 2)
            if a_ != b_:
                adj[a_, b_] = 2.0
        adj = sp.csr_array(adj)
    else:
        adj = _random_strong_sparse(n, 3 * n, seed)
    L = graphs.laplacian(adj)
    zd = graphs.left_null_vector(L.toarray(), "sum")
    zs = graphs.left_null_vector(L, "sum", method="lanczos")  # "lanczos" = any sparse method
    np.testing.assert_allclose(zs, zd, rtol=1e-8)
    ad = graphs.algebraic_connectivity(L.toarray(), zd, method="dense")
    for method in ["lanczos", "shift-invert"]:
        a_s = graphs.algebraic_connectivity(L, zd, method=method)  # type: ignore[arg-type]
        assert a_s == pytest.approx(ad, abs=1e-9, rel=1e-8)
    assert graphs.wu_algebraic_connectivity(L, method="lanczos") == pytest.approx(
        graphs.wu_algebraic_connectivity(L.toarray()), abs=1e-9
    )
    assert graphs.spectral_norm(L) == pytest.approx(np.linalg.norm(L.toarray(), 2), rel=1e-9)


def test_sparse_mu_bound_matches_dense() -> None:
    """mu_bound and kappa accept sparse L and agree with the dense computation."""
    adj = _random_strong_sparse(60, 120, seed=5)
    L = graphs.laplacian(adj)
    zeta = graphs.left_null_vector(L, "l2")
    assert graphs.mu_bound(L, zeta) == pytest.approx(graphs.mu_bound(L.toarray(), zeta), rel=1e-9)
    mu = 0.3 * graphs.mu_bound(L, zeta)
    assert graphs.kappa(mu, L, zeta) == pytest.approx(graphs.kappa(mu, L.toarray(), zeta), rel=1e-8)


# ------------------------------------------------------------------------------------------
# bad input: one test per error
# ------------------------------------------------------------------------------------------


def test_adjacency_not_square() -> None:
    with pytest.raises(ValueError, match="square"):
        graphs.validate_adjacency(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="square"):
        graphs.validate_adjacency(sp.csr_array(np.zeros((2, 3))))


def test_adjacency_not_2d() -> None:
    with pytest.raises(ValueError, match="2-D"):
        graphs.laplacian(np.zeros(3))


def test_adjacency_empty() -> None:
    with pytest.raises(ValueError, match="at least one node"):
        graphs.validate_adjacency(np.zeros((0, 0)))


def test_adjacency_negative() -> None:
    with pytest.raises(ValueError, match="negative"):
        graphs.laplacian(np.array([[0, -1], [1, 0]]))
    with pytest.raises(ValueError, match="negative"):
        graphs.laplacian(sp.csr_array(np.array([[0, -1.0], [1, 0]])))


def test_adjacency_diagonal() -> None:
    with pytest.raises(ValueError, match="diagonal"):
        graphs.laplacian(np.array([[1, 1], [1, 0]]))
    with pytest.raises(ValueError, match="diagonal"):
        graphs.is_strongly_connected(sp.csr_array(np.array([[1.0, 1], [1, 0]])))


def test_adjacency_nan() -> None:
    with pytest.raises(ValueError, match="NaN"):
        graphs.laplacian(np.array([[0, np.nan], [1, 0]]))
    with pytest.raises(ValueError, match="NaN"):
        graphs.laplacian(sp.csr_array(np.array([[0, np.nan], [1, 0]])))


def test_adjacency_inf() -> None:
    with pytest.raises(ValueError, match="inf"):
        graphs.has_spanning_tree(np.array([[0, np.inf], [1, 0]]))


def test_adjacency_non_numeric() -> None:
    with pytest.raises(ValueError, match="numeric"):
        graphs.laplacian([["a", "b"], ["c", "d"]])


def test_laplacian_positive_off_diagonal() -> None:
    with pytest.raises(ValueError, match="positive off-diagonal"):
        graphs.left_null_vector(np.array([[-1.0, 1.0], [1.0, -1.0]]))


def test_laplacian_row_sums() -> None:
    with pytest.raises(ValueError, match="row sums"):
        graphs.algebraic_connectivity(np.array([[2.0, -1.0], [-1.0, 1.0]]))
    with pytest.raises(ValueError, match="row sums"):
        graphs.reduced_laplacian(sp.csr_array(np.array([[2.0, -1.0], [-1.0, 1.0]])))


def test_not_strongly_connected() -> None:
    L = graphs.laplacian(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]]))  # a rooted path
    with pytest.raises(ValueError, match="not strongly connected"):
        graphs.left_null_vector(L)
    with pytest.raises(ValueError, match="not strongly connected"):
        graphs.algebraic_connectivity(L)
    with pytest.raises(ValueError, match="not strongly connected"):
        graphs.left_null_vector(sp.csr_array(L))


def test_mu_not_positive() -> None:
    L = graphs.laplacian(FAN_K5)
    zeta = graphs.left_null_vector(L)
    with pytest.raises(ValueError, match="mu must be > 0"):
        graphs.kappa(0.0, L, zeta)
    with pytest.raises(ValueError, match="mu must be > 0"):
        graphs.kappa(-0.1, L, zeta)


def test_zeta_not_a_left_null_vector() -> None:
    L = graphs.laplacian(ARSAL_A_STAR)
    published = np.array([0.5833, 0.25, 0.25, 0.5, 0.4167, 0.3333])  # rounded: residual 1e-4
    with pytest.raises(ValueError, match="not a left null vector"):
        graphs.mu_bound(L, published)


def test_zeta_not_positive() -> None:
    L = graphs.laplacian(FAN_K5)
    with pytest.raises(ValueError, match="strictly positive"):
        graphs.algebraic_connectivity(L, -np.ones(5))


def test_zeta_wrong_length() -> None:
    with pytest.raises(ValueError, match="length 5"):
        graphs.algebraic_connectivity(graphs.laplacian(FAN_K5), np.ones(4))


def test_bad_normalization() -> None:
    with pytest.raises(ValueError, match="normalization"):
        graphs.left_null_vector(graphs.laplacian(FAN_K5), "l1")  # type: ignore[arg-type]


def test_bad_method() -> None:
    with pytest.raises(ValueError, match="method"):
        graphs.algebraic_connectivity(graphs.laplacian(FAN_K5), method="qr")  # type: ignore[arg-type]


def test_shift_invert_needs_null_vector() -> None:
    adj = _random_strong_sparse(1200, 2400, seed=3)  # above DENSE_LIMIT, not balanced
    with pytest.raises(ValueError, match="shift-invert"):
        graphs.wu_algebraic_connectivity(graphs.laplacian(adj), method="shift-invert")


def test_reduction_needs_two_nodes() -> None:
    with pytest.raises(ValueError, match=">= 2"):
        graphs.reduction_matrix(1)
    with pytest.raises(ValueError, match="at least 2 nodes"):
        graphs.reduced_laplacian(np.zeros((1, 1)))


def test_connectivity_needs_two_nodes() -> None:
    with pytest.raises(ValueError, match="at least 2 nodes"):
        graphs.algebraic_connectivity(np.zeros((1, 1)))
    with pytest.raises(ValueError, match="at least 2 nodes"):
        graphs.wu_algebraic_connectivity(np.zeros((1, 1)))


def test_single_node() -> None:
    """One agent: trivially strongly connected with zeta = 1."""
    assert graphs.is_strongly_connected(np.zeros((1, 1)))
    np.testing.assert_array_equal(graphs.left_null_vector(np.zeros((1, 1))), [1.0])


@settings(max_examples=5)
@given(st.integers(2, 5))
def test_sparse_laplacian_matches_dense(n: int) -> None:
    """laplacian(sparse) is the same matrix as laplacian(dense), in CSR form."""
    adj = np.ones((n, n)) - np.eye(n)
    Ls = graphs.laplacian(sp.csr_array(adj))
    assert sp.issparse(Ls)
    np.testing.assert_array_equal(Ls.toarray(), graphs.laplacian(adj))
