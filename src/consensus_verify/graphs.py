"""Weighted digraphs of multi-agent systems: Laplacians, left null vectors, algebraic connectivity.

Conventions (those of both papers in this project):

* An **adjacency matrix** ``A = [a_ij]`` has ``a_ij > 0`` when agent ``i``
  *receives* information from agent ``j`` (an edge ``j -> i``); row ``i`` lists
  the in-neighbours of ``i``; ``a_ii = 0``.
* The **Laplacian** is ``L = D - A`` with ``D = diag(sum_j a_ij)`` (in-degrees), so
  ``L 1 = 0``. Every eigenvalue of ``L`` lies in the Gershgorin disc
  ``|z - d_max| <= d_max``, hence has a nonnegative real part, and ``0`` is a
  simple eigenvalue iff the graph has a directed spanning tree.
* A **left null vector** ``zeta`` (``zeta^T L = 0``) is positive iff the graph is
  strongly connected (Perron-Frobenius applied to ``c I - L``); by the
  matrix-tree theorem ``zeta_i`` is proportional to the principal minor of ``L``
  with row and column ``i`` deleted.

Dense ``numpy`` arrays are accepted everywhere; ``scipy.sparse`` matrices are
accepted by :func:`validate_adjacency`, :func:`laplacian`,
:func:`is_strongly_connected`, :func:`has_spanning_tree`, :func:`left_null_vector`,
:func:`algebraic_connectivity`, :func:`wu_algebraic_connectivity`,
:func:`spectral_norm`, :func:`mu_bound` and :func:`kappa`, with a cost close to
linear in the number of edges for the graphs met in practice (Krylov methods
first, a sparse factorisation only as a fallback; see :func:`left_null_vector`).

The topology-recovery part (:func:`graphs_with_left_null_vector`,
:func:`connectivity_table`) answers "which 0/1 digraphs have this published
``zeta``?" exactly, by a meet-in-the-middle enumeration.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any, Literal, TypeAlias

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike, NDArray

from consensus_verify._validation import as_square_matrix, as_vector, check_positive

__all__ = [
    "validate_adjacency",
    "check_laplacian",
    "laplacian",
    "reduction_matrix",
    "reduced_laplacian",
    "is_strongly_connected",
    "has_spanning_tree",
    "left_null_vector",
    "symmetrized_laplacian",
    "algebraic_connectivity",
    "wu_algebraic_connectivity",
    "wu_a2",
    "wu_a3",
    "symmetric_part_lambda2",
    "real_lambda2",
    "lhat_lambda2",
    "CONNECTIVITY_DEFINITIONS",
    "CONNECTIVITY_REFERENCES",
    "spectral_norm",
    "mu_bound",
    "kappa",
    "kappa_optimal_mu",
    "integer_direction",
    "IntegerDirection",
    "LeftNullGraphs",
    "graphs_with_left_null_vector",
    "connectivity_table",
    "matching_rows",
    "edge_list",
    "adjacency_from_edges",
    "EdgeDirection",
    "is_balanced",
    "mirror_laplacian",
    "mirror_lambda2",
    "laplacian_eigenvalues",
]

FloatArray = NDArray[np.float64]
#: A dense ndarray or a scipy.sparse matrix/array (scipy ships no usable stubs, hence Any).
Matrix: TypeAlias = Any
Normalization = Literal["sum", "max", "l2"]
Method = Literal["auto", "dense", "lanczos", "shift-invert"]
#: How a pair ``(i, j)`` of an edge list reads (:func:`adjacency_from_edges`).
EdgeDirection = Literal["receives-from", "sends-to", "undirected"]

#: Row sums of a Laplacian must vanish to ``LAPLACIAN_RTOL * max(1, max_i l_ii)``.
#: Forming ``L = D - A`` in floating point leaves row sums of at most
#: ``deg_i * eps * l_ii`` (about 1e-13 l_ii even for rows with 1000 entries), while a
#: matrix that is not a Laplacian has a row-sum defect comparable to its entries.
LAPLACIAN_RTOL = 1e-9

#: A left null vector is accepted if ``max_j |(zeta^T L)_j| <= NULL_RTOL * max(zeta) *
#: max_j sum_i |l_ij|`` (a normwise backward error). A backward-stable solve gives
#: ~ n * eps; Krylov solves are run to 1e-12 relative residual, so 1e-9 has room for
#: both while a 4-decimal rounded vector (backward error ~ 1e-4) is rejected.
NULL_RTOL = 1e-9

#: Graphs with at most this many nodes use dense linear algebra under ``method="auto"``.
DENSE_LIMIT = 1000


# ----------------------------------------------------------------------------------------------
# validation
# ----------------------------------------------------------------------------------------------


def _is_sparse(x: Any) -> bool:
    return bool(sp.issparse(x))


def _validate_sparse_square(value: Any, name: str) -> sp.csr_array:
    if value.ndim != 2 or value.shape[0] != value.shape[1]:
        raise ValueError(f"{name} must be square, got shape {value.shape}")
    if value.dtype.kind not in "biuf":
        raise ValueError(f"{name} must be a numeric matrix, got dtype {value.dtype}")
    mat = sp.csr_array(value, dtype=float)
    mat.sum_duplicates()
    mat.eliminate_zeros()  # an explicitly stored 0 is not an edge
    if not np.all(np.isfinite(mat.data)):
        bad = "NaN" if np.any(np.isnan(mat.data)) else "inf"
        raise ValueError(f"{name} contains {bad}; all entries must be finite")
    return mat


def validate_adjacency(adjacency: ArrayLike | Matrix, name: str = "adjacency") -> Matrix:
    """Check a weighted adjacency matrix and return it as float (dense, or sparse CSR).

    Raises ``ValueError`` naming the problem if ``adjacency`` is not numeric, not
    a square 2-D matrix, empty, contains NaN/inf or negative weights, or has a
    nonzero diagonal (self-loops are not part of the Laplacian model
    ``L = D - A``: they would cancel in ``D - A``, so they are rejected rather than
    silently ignored).
    """
    if _is_sparse(adjacency):
        mat = _validate_sparse_square(adjacency, name)
        if mat.shape[0] == 0:
            raise ValueError(f"{name} must have at least one node, got shape {mat.shape}")
        if np.any(mat.data < 0):
            raise ValueError(f"{name} has negative weights; edge weights must be >= 0")
        if np.any(mat.diagonal() != 0):
            raise ValueError(f"{name} has a nonzero diagonal (self-loops); a_ii must be 0")
        return mat
    arr = as_square_matrix(adjacency, name)  # numeric, 2-D, finite, square
    if arr.shape[0] == 0:
        raise ValueError(f"{name} must have at least one node, got shape {arr.shape}")
    if np.any(arr < 0):
        i, j = np.argwhere(arr < 0)[0]
        raise ValueError(
            f"{name} has negative weights (entry ({i}, {j}) = {arr[i, j]}); weights must be >= 0"
        )
    if np.any(np.diag(arr) != 0):
        raise ValueError(f"{name} has a nonzero diagonal (self-loops); a_ii must be 0")
    return arr


def check_laplacian(L: ArrayLike | Matrix, name: str = "L", rtol: float = LAPLACIAN_RTOL) -> Matrix:
    """Check that ``L`` is a graph Laplacian and return it as float (dense or sparse CSR).

    A Laplacian is square, finite, has nonpositive off-diagonal entries and zero
    row sums; the row sums must vanish to ``rtol * max(1, max_i l_ii)`` (see
    :data:`LAPLACIAN_RTOL` for why that tolerance). Raises ``ValueError`` otherwise.
    """
    if _is_sparse(L):
        mat = _validate_sparse_square(L, name)
        diag = mat.diagonal()
        off = mat - sp.diags_array(diag, format="csr")
        off_max = float(off.data.max()) if off.nnz else 0.0
        rows = np.asarray(mat.sum(axis=1)).ravel()
    else:
        mat = as_square_matrix(L, name)
        diag = np.diag(mat).copy()
        off_d = mat - np.diag(diag)
        off_max = float(off_d.max()) if mat.size else 0.0
        rows = mat.sum(axis=1)
    if mat.shape[0] == 0:
        raise ValueError(f"{name} must have at least one node, got shape {mat.shape}")
    if off_max > 0:
        raise ValueError(
            f"{name} is not a Laplacian: it has a positive off-diagonal entry ({off_max}); "
            "off-diagonal entries l_ij = -a_ij must be <= 0"
        )
    scale = max(1.0, float(np.max(np.abs(diag))))
    worst = float(np.max(np.abs(rows)))
    if worst > rtol * scale:
        raise ValueError(
            f"{name} is not a Laplacian: row sums must be 0 (largest |row sum| = {worst:.3g} "
            f"> tolerance {rtol * scale:.3g})"
        )
    return mat


def _adjacency_of(L: Matrix) -> Matrix:
    """Adjacency ``A = D - L`` of a (validated) Laplacian, zeros dropped."""
    if _is_sparse(L):
        csr = sp.csr_array(L)
        adj = sp.diags_array(csr.diagonal(), format="csr") - csr
        adj.eliminate_zeros()
        return adj
    dense = np.asarray(L)
    return np.diag(np.diag(dense)) - dense


# ----------------------------------------------------------------------------------------------
# Laplacian, reduction
# ----------------------------------------------------------------------------------------------


def laplacian(adjacency: ArrayLike | Matrix) -> Matrix:
    """Graph Laplacian ``L = D - A`` with ``D = diag(sum_j a_ij)`` (in-degree Laplacian).

    Fan et al., Sec. 2 (``l_ii = sum_j a_ij``, ``l_ij = -a_ij``); Arsal et al. (2024),
    Sec. 2. Row ``i`` of ``L`` couples agent ``i`` to the agents it receives from,
    so the protocol ``u_i = K sum_j a_ij (x_j - x_i)`` reads ``u = -(L (x) K) x``.
    Dense in, dense out; ``scipy.sparse`` in, CSR out.

    >>> laplacian([[0, 1], [0, 0]])
    array([[ 1., -1.],
           [ 0.,  0.]])
    """
    adj = validate_adjacency(adjacency)
    if _is_sparse(adj):
        deg = np.asarray(adj.sum(axis=1)).ravel()
        out = sp.diags_array(deg, format="csr") - adj
        return sp.csr_array(out)
    arr = np.asarray(adj)
    return np.diag(arr.sum(axis=1)) - arr


def reduction_matrix(n: int) -> FloatArray:
    """``M = [-1_{n-1}, I_{n-1}]``, the map ``x -> z`` with ``z_i = x_i - x_1`` (i = 2..n).

    Fan et al., error variables before eq. (4-1): ``z = (M (x) I) x``. Needs ``n >= 2``.
    """
    if not isinstance(n, int | np.integer) or n < 2:
        raise ValueError(f"n must be an integer >= 2, got {n!r}")
    return np.hstack([-np.ones((n - 1, 1)), np.eye(n - 1)])


def reduced_laplacian(L: ArrayLike | Matrix) -> FloatArray:
    """Reduced Laplacian ``Lbar_ij = l_ij - l_1j`` (i, j = 2..n) of the error dynamics.

    Fan et al., eq. (4-1)/(5): with ``z_i = x_i - x_1``, the rows of ``L`` summing to
    zero give ``u_i - u_1 = -K sum_{j>=2} (l_ij - l_1j) z_j``, i.e.
    ``z' = (I (x) A) z - (Lbar (x) BK) z(t - tau) + ...``. Entry-wise:
    ``Lbar_ii = sum_k a_ik + a_1i`` and ``Lbar_ij = a_1j - a_ij`` (i != j).

    It satisfies ``M L = Lbar M`` with ``M = reduction_matrix(n)``, hence
    ``spec(L) = {0} U spec(Lbar)`` (``T0 L T0^{-1} = [[0, r^T], [0, Lbar]]`` with
    ``T0 = [[1, 0], [-1, I]]``). A sparse ``L`` is densified (``Lbar`` is dense:
    row 1 of ``L`` is subtracted from every row). For the complete digraph,
    ``Lbar = n I``.
    """
    mat = check_laplacian(L)
    dense = mat.toarray() if _is_sparse(mat) else np.asarray(mat)
    n = dense.shape[0]
    if n < 2:
        raise ValueError(f"L must have at least 2 nodes for a reduced Laplacian, got {n}")
    return dense[1:, 1:] - dense[0:1, 1:]


# ----------------------------------------------------------------------------------------------
# connectivity
# ----------------------------------------------------------------------------------------------


def _components(adj: Matrix) -> tuple[int, NDArray[np.int32]]:
    graph = sp.csr_array(adj) if _is_sparse(adj) else sp.csr_array(np.asarray(adj) > 0)
    # csgraph reads graph[u, v] != 0 as an edge u -> v; strong components do not
    # depend on the orientation, so the receive-convention matrix can be used as is.
    ncomp, labels = csgraph.connected_components(graph, directed=True, connection="strong")
    return int(ncomp), labels


def is_strongly_connected(adjacency: ArrayLike | Matrix) -> bool:
    """True iff every agent can reach every other along directed edges.

    Computed with ``scipy.sparse.csgraph.connected_components(connection="strong")``
    (Tarjan/Pearce, linear in edges). Arsal et al. (2024), Assumption 2.
    """
    adj = validate_adjacency(adjacency)
    return _components(adj)[0] == 1


def has_spanning_tree(adjacency: ArrayLike | Matrix) -> bool:
    """True iff some agent (a root) reaches all agents along the information flow ``j -> i``.

    Equivalent to: the condensation (DAG of strong components) has exactly one
    source component, i.e. exactly one strong component receives nothing from
    outside itself. Also equivalent to ``0`` being a simple eigenvalue of ``L``
    (Ren & Beard 2005, Lemma 3.3). Strong components from
    ``scipy.sparse.csgraph``; linear in edges.
    """
    adj = validate_adjacency(adjacency)
    ncomp, labels = _components(adj)
    coo = sp.coo_array(adj) if _is_sparse(adj) else sp.coo_array(np.asarray(adj) > 0)
    rows, cols = coo.row, coo.col  # a_ij > 0: i receives from j
    cross = labels[rows] != labels[cols]
    has_input = np.zeros(ncomp, dtype=bool)
    has_input[labels[rows[cross]]] = True
    return int(np.count_nonzero(~has_input)) == 1


# ----------------------------------------------------------------------------------------------
# left null vector
# ----------------------------------------------------------------------------------------------


def _normalize(zeta: FloatArray, normalization: str) -> FloatArray:
    if normalization == "sum":
        return zeta / zeta.sum()
    if normalization == "max":
        return zeta / zeta.max()
    if normalization == "l2":
        return zeta / np.linalg.norm(zeta)
    raise ValueError(f"normalization must be 'sum', 'max' or 'l2', got {normalization!r}")


def _null_backward_error(L: Matrix, zeta: FloatArray) -> float:
    """``max_j |(zeta^T L)_j| / (max zeta * max_j sum_i |l_ij|)``."""
    if _is_sparse(L):
        res = np.asarray(sp.csr_array(L).T @ zeta).ravel()
        colsum = np.asarray(abs(sp.csr_array(L)).sum(axis=0)).ravel()
    else:
        res = np.asarray(L).T @ zeta
        colsum = np.abs(np.asarray(L)).sum(axis=0)
    denom = float(np.max(np.abs(zeta))) * max(float(colsum.max()), 1e-300)
    return float(np.max(np.abs(res))) / denom


#: A sparse matrix is factorised directly (no pivoting, in reverse Cuthill-McKee order) when
#: its RCM envelope has at most ``ENVELOPE_LIMIT`` entries and the factorisation at most
#: ``ENVELOPE_FLOPS`` flops (sum of squared row widths). Then fill is confined to the envelope
#: (about 8 * 2e7 bytes = 160 MB worst case, ~1 s), e.g. rings, paths, thin grids -- exactly the
#: graphs whose tiny spectral gap makes Krylov methods slow. Expander-like graphs have huge
#: envelopes but a large gap, and go to Krylov methods instead.
ENVELOPE_LIMIT = 20_000_000
ENVELOPE_FLOPS = 2e9


class _Factor:
    """Sparse LU of ``M`` (RCM-permuted, diagonal pivots) if its envelope is small, else None."""

    def __init__(self, M: Any) -> None:
        n = M.shape[0]
        pattern = sp.csr_array(abs(M) + abs(M).T)
        perm = csgraph.reverse_cuthill_mckee(pattern, symmetric_mode=True)
        pp = sp.coo_array(pattern[perm][:, perm])
        first = np.arange(n)
        np.minimum.at(first, pp.row, pp.col)
        widths = (np.arange(n) - first).astype(float)
        self.envelope = float(2 * widths.sum() + n)
        self.flops = float(np.sum(widths**2))
        self.perm = perm
        self.lu: Any = None
        if self.envelope <= ENVELOPE_LIMIT and self.flops <= ENVELOPE_FLOPS:
            mp = sp.csc_array(sp.csr_array(M)[perm][:, perm])
            # No pivoting is needed: the grounded L^T is column diagonally dominant (L has zero
            # row sums), so Gaussian elimination has growth factor <= 2 (Golub & Van Loan,
            # Thm 3.4.3), and grounded Lhat is SPD. Natural (RCM) order keeps fill in the envelope.
            self.lu = spla.splu(mp, permc_spec="NATURAL", diag_pivot_thresh=0.0)
            self.inv = np.empty(n, dtype=np.intp)
            self.inv[perm] = np.arange(n)

    @property
    def ok(self) -> bool:
        return self.lu is not None

    def solve(self, b: FloatArray) -> FloatArray:
        b = np.asarray(b, dtype=float).ravel()
        return np.asarray(self.lu.solve(b[self.perm]), dtype=float)[self.inv]


def _sparse_solve(M: Any, b: FloatArray) -> FloatArray:
    """Solve ``M y = b`` for a sparse nonsingular M-matrix ``M`` at near-linear cost.

    Order: direct LU inside the RCM envelope when that is small (:class:`_Factor`);
    else BiCGSTAB with a Jacobi preconditioner started from ``y = 1`` (exact for
    balanced graphs; a structured start such as ``0`` can break BiCGSTAB down on
    integer-weight graphs); else GMRES preconditioned by an incomplete LU; else a
    general sparse LU (``splu``, may fill in heavily). Each candidate must reach a
    true relative residual of 1e-10.
    """
    nrm_b = float(np.linalg.norm(b))
    target = 1e-10 * nrm_b

    def good(y: Any) -> bool:
        return bool(np.all(np.isfinite(y)) and np.linalg.norm(M @ y - b) <= target)

    factor = _Factor(M)
    if factor.ok:
        y = factor.solve(b)
        if good(y):
            return y
    jacobi = sp.diags_array(1.0 / M.diagonal(), format="csr")
    y, _ = spla.bicgstab(M, b, x0=np.ones(M.shape[0]), M=jacobi, rtol=1e-13, atol=0.0, maxiter=2000)
    if good(y):
        return np.asarray(y, dtype=float)
    try:
        ilu = spla.spilu(sp.csc_array(M), drop_tol=1e-5, fill_factor=10)
        prec = spla.LinearOperator(M.shape, matvec=ilu.solve)  # type: ignore[arg-type]
        y, _ = spla.gmres(M, b, M=prec, rtol=1e-13, atol=0.0, restart=60, maxiter=50)
        if good(y):
            return np.asarray(y, dtype=float)
    except RuntimeError:  # singular incomplete factor
        pass
    return np.asarray(spla.splu(sp.csc_array(M)).solve(b), dtype=float)


def left_null_vector(
    L: ArrayLike | Matrix,
    normalization: Normalization = "sum",
    *,
    method: Method = "auto",
) -> FloatArray:
    """Positive left null vector ``zeta`` (``zeta^T L = 0``) of a strongly connected digraph.

    Arsal et al. (2024), Lemma 1 (from Yu et al. 2010): for a strongly connected
    graph ``zeta`` is unique up to scale and strictly positive. The scale must be
    chosen explicitly because ``zeta_M = max zeta`` enters the gain bound
    (:func:`mu_bound`):

    * ``"sum"``: ``sum zeta = 1`` (the consensus value weights: ``x_i -> zeta^T x(0)``);
    * ``"max"``: ``max zeta = 1`` (Wu's ``compute_left_ev``);
    * ``"l2"``: ``||zeta||_2 = 1`` (MATLAB ``null``; Arsal et al. publish
      ``[0.5833 0.25 0.25 0.5 0.4167 0.3333] = [7,3,3,6,5,4]/12``).

    Computation: one equation of ``L^T zeta = 0`` is replaced by ``zeta_k = 1`` for
    the node ``k`` of largest in-degree, leaving ``L_{-k,-k}^T y = -L_{k,-k}^T``,
    whose matrix is a nonsingular M-matrix when the graph is strongly connected
    (so ``y > 0``). Dense: LU (``scipy.linalg.solve``). Sparse: a banded LU when
    the reverse Cuthill-McKee envelope is small, else Jacobi-BiCGSTAB, then
    ILU-GMRES, then a general sparse LU as the last resort (see ``_sparse_solve``). The result is
    accepted only if its normwise backward error is below :data:`NULL_RTOL` and it
    is strictly positive; otherwise ``RuntimeError``.

    Raises ``ValueError`` naming "not strongly connected" if the graph is not
    (then ``zeta`` has zero entries, or is not unique).
    """
    mat = check_laplacian(L)
    if normalization not in ("sum", "max", "l2"):
        raise ValueError(f"normalization must be 'sum', 'max' or 'l2', got {normalization!r}")
    adj = _adjacency_of(mat)
    if _components(adj)[0] != 1:
        raise ValueError(
            "graph is not strongly connected: its left null vector is not positive "
            "(or not unique), so zeta is undefined"
        )
    n = mat.shape[0]
    if n == 1:
        return np.ones(1)
    use_dense = method == "dense" or (method == "auto" and n <= DENSE_LIMIT)
    if use_dense:
        dense = mat.toarray() if _is_sparse(mat) else np.asarray(mat)
        k = int(np.argmax(np.diag(dense)))
        keep = np.arange(n) != k
        y = sla.solve(dense[np.ix_(keep, keep)].T, -dense[k, keep])
        zeta = np.empty(n)
        zeta[keep], zeta[k] = y, 1.0
    else:
        csr = sp.csr_array(mat)
        k = int(np.argmax(csr.diagonal()))
        keep = np.flatnonzero(np.arange(n) != k)
        lt = sp.csc_array(csr.T)
        M = sp.csc_array(lt[keep][:, keep])
        b = -np.asarray(lt[keep][:, [k]].toarray()).ravel()
        sol = _sparse_solve(M, b)
        zeta = np.empty(n)
        zeta[keep], zeta[k] = sol, 1.0
    err = _null_backward_error(mat, zeta)
    if not np.all(np.isfinite(zeta)) or err > NULL_RTOL:
        raise RuntimeError(f"left null vector inaccurate: backward error {err:.3g} > {NULL_RTOL:g}")
    if np.any(zeta <= 0):
        raise RuntimeError(
            "computed left null vector has nonpositive entries although the graph is strongly "
            f"connected (min {zeta.min():.3g}); the weights are too ill-conditioned"
        )
    return _normalize(zeta, normalization)


def _check_zeta(L: Matrix, zeta: ArrayLike) -> FloatArray:
    z = as_vector(zeta, "zeta", size=L.shape[0])
    if np.any(z <= 0):
        raise ValueError("zeta must be strictly positive (a strongly connected graph's zeta is)")
    err = _null_backward_error(L, z)
    if err > NULL_RTOL:
        raise ValueError(
            f"zeta is not a left null vector of L: backward error of zeta^T L = 0 is {err:.3g} "
            f"> {NULL_RTOL:g} (a rounded published zeta must be recomputed with left_null_vector)"
        )
    return z


# ----------------------------------------------------------------------------------------------
# algebraic connectivity
# ----------------------------------------------------------------------------------------------


def symmetrized_laplacian(L: ArrayLike | Matrix, zeta: ArrayLike) -> Matrix:
    """``Lhat = (Xi L + L^T Xi) / 2`` with ``Xi = diag(zeta)`` (Arsal et al. (2024), after (29)).

    ``Xi L`` has zero row *and* column sums (``zeta^T L = 0``), so ``Lhat`` is the
    Laplacian of an undirected graph with weights ``(zeta_i a_ij + zeta_j a_ji)/2``:
    symmetric, positive semidefinite, ``Lhat 1 = 0``.
    """
    mat = check_laplacian(L)
    z = _check_zeta(mat, zeta)
    if _is_sparse(mat):
        xl = sp.diags_array(z) @ sp.csr_array(mat)
        return sp.csr_array((xl + xl.T) * 0.5)
    xl_d = z[:, None] * np.asarray(mat)
    return 0.5 * (xl_d + xl_d.T)


def _min_on_complement_dense(S: FloatArray, u: FloatArray, W: FloatArray | None = None) -> float:
    """``min_{x perp u, x != 0} x^T S x / x^T W x`` (``W = I`` if None), dense."""
    Q = sla.null_space(u[None, :])  # orthonormal basis of u-perp (SVD)
    sq = Q.T @ S @ Q
    sq = 0.5 * (sq + sq.T)
    if W is None:
        return float(sla.eigvalsh(sq)[0])
    wq = Q.T @ W @ Q
    return float(sla.eigh(sq, 0.5 * (wq + wq.T), eigvals_only=True)[0])


#: A sparse eigenpair ``(lam, v)`` is accepted if ``||S v - lam v|| <= EIG_RTOL * s`` (``s`` a
#: Gershgorin bound of ``||S||``). For symmetric ``S`` some eigenvalue lies within the residual
#: norm of ``lam`` (Bauer-Fike), so the absolute error of ``a(L)`` is at most ``EIG_RTOL * s``;
#: ARPACK with ``tol=1e-12`` and shift-invert both reach ~1e-13 s.
EIG_RTOL = 1e-10


def _min_on_complement_sparse(S: Any, u: FloatArray, method: str, null_eigvec: bool) -> float:
    """Smallest eigenvalue of the symmetric sparse ``S`` restricted to ``u-perp`` (``||u|| = 1``).

    ``"lanczos"``: ARPACK (``eigsh``, which="SA") on the deflated operator
    ``P S P + s u u^T`` (``P = I - u u^T``, ``s`` a Gershgorin upper bound of ``S``,
    so ``u`` is pushed to the top of the spectrum and the smallest eigenvalue is
    the restricted minimum). Fast when that eigenvalue is well separated
    (expander-like graphs).

    ``"shift-invert"`` (only when ``S u = 0`` and ``S`` is positive semidefinite
    with the simple null vector ``u``, as for ``Xi^{-1/2} Lhat Xi^{-1/2}``): Lanczos
    on the pseudo-inverse ``P S^+ P``, applied through the *grounded* matrix
    ``S_{-k,-k}`` (row and column ``k`` deleted; positive definite); its largest
    eigenvalue is ``1 / answer``, separated from the next by ``lambda_3 /
    lambda_2``, so no shift has to be guessed. ``S_{-k,-k}`` is factorised by an
    envelope LU in RCM order when the envelope is small (rings, paths, thin
    grids), else by SuperLU.

    ``"auto"``: shift-invert if ``S u = 0`` and the envelope is small, else Lanczos,
    falling back to shift-invert. The eigenpair is accepted only if its residual
    is below :data:`EIG_RTOL` ``* s``.
    """
    n = S.shape[0]
    abs_rows = np.asarray(abs(S).sum(axis=1)).ravel()
    s = float(abs_rows.max()) + 1.0
    v0 = np.random.default_rng(0).standard_normal(n)  # fixed seed: reproducible
    v0 -= u * (u @ v0)
    if method == "shift-invert" and not null_eigvec:
        raise ValueError("method='shift-invert' needs S u = 0 (Yu's a(L)); use 'lanczos'")
    factor: _Factor | None = None
    keep = np.arange(n) != int(np.argmax(np.abs(u)))
    if null_eigvec and method in ("auto", "shift-invert"):
        # grounded matrix S_{-k,-k}: positive definite because S >= 0 has the simple null vector u
        factor = _Factor(sp.csr_array(S)[keep][:, keep])

    def shift_invert() -> tuple[float, FloatArray]:
        # Lanczos on P S^+ P: for b perp u, x = [S_{-k,-k}^{-1} b_{-k}; 0] solves S x = b (row k
        # follows from u^T S = 0 = u^T b), and P x = S^+ b. Largest eigenvalue = 1 / answer.
        if factor is not None and factor.ok:
            solve: Callable[[FloatArray], FloatArray] = factor.solve
        else:
            solve = spla.splu(sp.csc_array(sp.csr_array(S)[keep][:, keep])).solve

        def apply(b: FloatArray) -> FloatArray:
            b = np.asarray(b, dtype=float).ravel()
            b = b - u * (u @ b)
            x = np.zeros(n)
            x[keep] = solve(b[keep])
            return x - u * (u @ x)

        op = spla.LinearOperator((n, n), matvec=apply, dtype=float)  # type: ignore[arg-type]
        vals, vecs = spla.eigsh(op, k=1, which="LA", v0=v0, tol=1e-12, ncv=min(n, 20))
        return 1.0 / float(vals[0]), vecs[:, 0]

    def lanczos() -> tuple[float, FloatArray]:
        def matvec(x: FloatArray) -> FloatArray:
            x = np.asarray(x).ravel()
            px = x - u * (u @ x)
            spx = S @ px
            return spx - u * (u @ spx) + s * u * (u @ x)

        op = spla.LinearOperator((n, n), matvec=matvec, dtype=float)  # type: ignore[arg-type]
        vals, vecs = spla.eigsh(op, k=1, which="SA", v0=v0, tol=1e-12, ncv=min(n, 30), maxiter=300)
        return float(vals[0]), vecs[:, 0]

    def accept(lam: float, vec: FloatArray) -> float | None:
        vec = vec - u * (u @ vec)
        vec = vec / np.linalg.norm(vec)
        resid = S @ vec - lam * vec
        resid -= u * (u @ resid)
        return lam if np.linalg.norm(resid) <= EIG_RTOL * s else None

    if method == "shift-invert" or (method == "auto" and factor is not None and factor.ok):
        attempts = [shift_invert]
    elif method == "lanczos" or not null_eigvec:
        attempts = [lanczos]
    else:
        attempts = [lanczos, shift_invert]
    last = ""
    for attempt in attempts:
        try:
            got = accept(*attempt())
        except spla.ArpackNoConvergence as exc:
            last = f"{attempt.__name__}: {exc}"
            continue
        if got is not None:
            return got
        last = f"{attempt.__name__}: residual above {EIG_RTOL:g} * {s:.3g}"
    raise RuntimeError(f"sparse eigensolver did not converge to the required accuracy ({last})")


def _yu_parts(L: Matrix, zeta: ArrayLike | None) -> tuple[Matrix, FloatArray]:
    mat = check_laplacian(L)
    if mat.shape[0] < 2:
        raise ValueError("algebraic connectivity needs at least 2 nodes")
    z = left_null_vector(mat, "l2") if zeta is None else _check_zeta(mat, zeta)
    return mat, z


def algebraic_connectivity(
    L: ArrayLike | Matrix, zeta: ArrayLike | None = None, method: Method = "auto"
) -> float:
    """General algebraic connectivity ``a(L)`` of a strongly connected digraph.

    Yu, Chen, Cao & Kurths (2010), Definition (as used in Arsal et al. (2024),
    Lemma 1)::

        a(L) = min_{x^T zeta = 0, x != 0}  x^T Lhat x / x^T Xi x,
        Xi = diag(zeta),  Lhat = (Xi L + L^T Xi) / 2.

    Because ``Lhat 1 = 0`` and the ``Xi``-orthogonal complement of ``1`` is
    ``{x : zeta^T x = 0}``, ``a(L)`` is the 2nd smallest generalised eigenvalue of
    ``(Lhat, Xi)``, equivalently ``lambda_2(Xi^{-1/2} Lhat Xi^{-1/2})``. It is
    invariant under ``zeta -> c zeta`` and positive for strongly connected graphs;
    for an undirected connected graph (``zeta = c 1``) it equals the Fiedler value
    ``lambda_2(L)``. It equals Wu's (2005) ``a_3`` (see :func:`wu_a3`).

    Parameters
    ----------
    zeta
        A positive left null vector of ``L`` (any scale); computed if omitted.
        Checked to be one (``ValueError`` otherwise).
    method
        ``"dense"``: ``scipy.linalg.eigh(Q^T Lhat Q, Q^T Xi Q)`` with ``Q`` an
        orthonormal basis of ``zeta-perp`` -- the definition verbatim.
        ``"lanczos"`` / ``"shift-invert"``: ARPACK on the sparse
        ``Xi^{-1/2} Lhat Xi^{-1/2}`` with the known null vector ``Xi^{1/2} 1``
        deflated (see ``_min_on_complement_sparse``). ``"auto"``: dense up to
        :data:`DENSE_LIMIT` nodes; above, shift-invert with an envelope LU when the
        reverse Cuthill-McKee envelope is small (long, thin graphs: tiny ``a(L)``,
        cheap factorisation), else Lanczos (expander-like graphs: large envelope,
        well-separated ``a(L)``), falling back to shift-invert. The sparse result
        has absolute error at most :data:`EIG_RTOL` times a Gershgorin bound of
        ``||Xi^{-1/2} Lhat Xi^{-1/2}||`` (checked from the residual).
    """
    mat, z = _yu_parts(L, zeta)
    n = mat.shape[0]
    if method not in ("auto", "dense", "lanczos", "shift-invert"):
        raise ValueError(f"method must be auto, dense, lanczos or shift-invert, got {method!r}")
    if method == "dense" or (method == "auto" and n <= DENSE_LIMIT):
        dense = mat.toarray() if _is_sparse(mat) else np.asarray(mat)
        xl = z[:, None] * dense
        lhat = 0.5 * (xl + xl.T)
        return _min_on_complement_dense(lhat, z, np.diag(z))
    csr = sp.csr_array(mat)
    xl_s = sp.diags_array(z) @ csr
    lhat_s = (xl_s + xl_s.T) * 0.5
    dm = sp.diags_array(1.0 / np.sqrt(z))
    Y = sp.csr_array(dm @ lhat_s @ dm)
    u = np.sqrt(z)
    u /= np.linalg.norm(u)
    return _min_on_complement_sparse(Y, u, method, null_eigvec=True)


def wu_algebraic_connectivity(L: ArrayLike | Matrix, method: Method = "auto") -> float:
    """Wu's (2005) ``a_1(L) = min_{x perp 1, x != 0} x^T ((L + L^T)/2) x / x^T x``.

    C. W. Wu, "Algebraic connectivity of directed graphs", Linear and Multilinear
    Algebra 53(3):203-223, 2005 (``a(G)`` there; ``a_1`` in Wu's 2007 book and in
    postvakje/algebraic-connectivity-directed). Needs no ``zeta`` and may be
    negative for directed graphs (it is ``> 0`` for connected undirected graphs,
    where it is the Fiedler value). Scale-free. Dense: ``eigvalsh(Q^T S Q)``;
    sparse: deflated Lanczos (shift-invert also available for balanced digraphs,
    whose symmetric part has ``S 1 = 0``).
    """
    mat = check_laplacian(L)
    n = mat.shape[0]
    if n < 2:
        raise ValueError("algebraic connectivity needs at least 2 nodes")
    u = np.full(n, 1.0 / math.sqrt(n))
    if method == "dense" or (method == "auto" and n <= DENSE_LIMIT):
        dense = mat.toarray() if _is_sparse(mat) else np.asarray(mat)
        return _min_on_complement_dense(0.5 * (dense + dense.T), u)
    csr = sp.csr_array(mat)
    sym = sp.csr_array((csr + csr.T) * 0.5)
    # balanced digraph (1^T L = 0): the symmetric part is a Laplacian, S 1 = 0, S >= 0
    balanced = float(np.max(np.abs(csr.sum(axis=0)))) <= LAPLACIAN_RTOL * max(
        1.0, float(csr.diagonal().max())
    )
    return _min_on_complement_sparse(sym, u, method, null_eigvec=balanced)


def _dense_laplacian(L: ArrayLike | Matrix) -> FloatArray:
    mat = check_laplacian(L)
    dense = mat.toarray() if _is_sparse(mat) else np.asarray(mat, dtype=float)
    if dense.shape[0] < 2:
        raise ValueError("algebraic connectivity needs at least 2 nodes")
    return dense


def wu_a2(L: ArrayLike | Matrix) -> float:
    """Wu's ``a_2 = min_{x perp 1} x^T ((W L + L^T W)/2) x / x^T x``, ``W = diag(w)``, ``max w = 1``.

    C. W. Wu, "On Rayleigh-Ritz ratios of a generalized Laplacian matrix of
    directed graphs", Linear Algebra Appl. 402:207-227, 2005 (``tilde a``; ``a_2``
    in postvakje/algebraic-connectivity-directed, which normalises the left
    eigenvector ``w`` to ``max w = 1``). Depends on that normalisation (scales
    with it). Dense only; strongly connected graphs only.
    """
    dense = _dense_laplacian(L)
    w = left_null_vector(dense, "max")
    n = dense.shape[0]
    wl = w[:, None] * dense
    return _min_on_complement_dense(0.5 * (wl + wl.T), np.full(n, 1.0 / math.sqrt(n)))


def wu_a3(L: ArrayLike | Matrix) -> float:
    """Wu's ``a_3 = min_{x perp 1} x^T Lhat x / x^T U x``, ``U = W - w w^T / sum(w)``.

    C. W. Wu (2005, LAA 402), proof of Theorem 21; ``a_3`` in
    postvakje/algebraic-connectivity-directed. Scale-free, and equal to Yu's
    :func:`algebraic_connectivity` (both quotients are invariant under
    ``x -> x + c 1``; choosing ``c`` with ``w^T x = 0`` turns ``x^T U x`` into
    ``x^T W x``) -- computed here by a *different* route, as a cross-check. Dense.
    """
    dense = _dense_laplacian(L)
    w = left_null_vector(dense, "max")
    n = dense.shape[0]
    wl = w[:, None] * dense
    U = np.diag(w) - np.outer(w, w) / w.sum()
    return _min_on_complement_dense(0.5 * (wl + wl.T), np.full(n, 1.0 / math.sqrt(n)), U)


def symmetric_part_lambda2(L: ArrayLike | Matrix) -> float:
    """``lambda_2((L + L^T)/2)``: the Fiedler value for undirected graphs (Fiedler 1973).

    For a directed graph ``1`` is an eigenvector of ``(L + L^T)/2`` only if the
    graph is balanced, so this differs from :func:`wu_algebraic_connectivity` in
    general (Cauchy interlacing: ``lambda_1 <= a_1 <= lambda_2``). Dense.
    """
    dense = _dense_laplacian(L)
    return float(sla.eigvalsh(0.5 * (dense + dense.T))[1])


def real_lambda2(L: ArrayLike | Matrix) -> float:
    """``Re lambda_2(L)``: the second smallest real part of the eigenvalues of ``L``.

    The asymptotic decay rate of the disagreement of ``x' = -L x`` on a digraph with a
    spanning tree (the slowest non-zero mode ``exp(-lambda_2 t)``). It is *not* the rate
    Olfati-Saber & Murray (2004) prove for balanced digraphs: theirs is
    ``lambda_2`` of the mirror graph, ``lambda_2((L + L^T)/2)``
    (:func:`mirror_lambda2`), a guaranteed rate for all ``t >= 0`` (the disagreement
    function ``|delta|^2`` decays at least as ``exp(-2 lambda_2(L_s) t)``). On a
    balanced digraph ``lambda_2(L_s) <= Re lambda_2(L)``: an eigenvector ``v`` of a
    non-zero eigenvalue is orthogonal to ``1`` (as ``1^T L = 0``), and
    ``Re lambda = v^* L_s v / |v|^2 >= lambda_2(L_s)`` (Bendixson). Dense.
    """
    dense = _dense_laplacian(L)
    return float(np.sort(np.linalg.eigvals(dense).real)[1])


def lhat_lambda2(L: ArrayLike | Matrix, normalization: Normalization = "l2") -> float:
    """``lambda_2(Lhat)`` with ``zeta`` normalised as given (a misreading of Yu's definition).

    Not a published definition; kept because it is a plausible way a published
    ``a(L)`` could have been computed (the ``Xi`` denominator dropped). Scales
    linearly with the normalisation of ``zeta``. Dense.
    """
    dense = _dense_laplacian(L)
    z = left_null_vector(dense, normalization)
    xl = z[:, None] * dense
    return float(sla.eigvalsh(0.5 * (xl + xl.T))[1])


def _yu(L: ArrayLike | Matrix) -> float:
    return algebraic_connectivity(L)


def _wu_a1(L: ArrayLike | Matrix) -> float:
    return wu_algebraic_connectivity(L)


#: Definitions of the algebraic connectivity of a digraph in use, by name -> function(L).
CONNECTIVITY_DEFINITIONS: dict[str, Callable[[Any], float]] = {
    "yu2010": _yu,
    "wu2005_a1": _wu_a1,
    "wu2005_a2": wu_a2,
    "wu2005_a3": wu_a3,
    "fiedler_sym": symmetric_part_lambda2,
    "re_lambda2": real_lambda2,
    "lambda2_lhat_l2": lhat_lambda2,
}

#: Where each entry of :data:`CONNECTIVITY_DEFINITIONS` comes from.
CONNECTIVITY_REFERENCES: dict[str, str] = {
    "yu2010": "Yu, Chen, Cao, Kurths, IEEE TSMC-B 40(3):881-891 (2010); Arsal et al. (2024), Lemma 1",
    "wu2005_a1": "Wu, Linear Multilinear Algebra 53(3):203-223 (2005), a(G)",
    "wu2005_a2": "Wu, Linear Algebra Appl. 402:207-227 (2005), tilde a (w with max 1)",
    "wu2005_a3": "Wu, Linear Algebra Appl. 402:207-227 (2005), proof of Thm 21 (= yu2010)",
    "fiedler_sym": "Fiedler, Czech. Math. J. 23:298-305 (1973), lambda_2((L+L^T)/2); for a "
    "balanced digraph the mirror-graph rate of Olfati-Saber & Murray, IEEE TAC 49(9):1520-1533 "
    "(2004)",
    "re_lambda2": "Re lambda_2(L): the asymptotic rate of x' = -L x (not a connectivity "
    "definition of Olfati-Saber & Murray (2004), whose balanced-digraph rate is lambda_2 of the "
    "mirror graph, see fiedler_sym / mirror_lambda2)",
    "lambda2_lhat_l2": "lambda_2(Lhat) with ||zeta||_2 = 1 (not published; scale-dependent)",
}


# ----------------------------------------------------------------------------------------------
# gain bound (Arsal et al. 2024, Theorem 1)
# ----------------------------------------------------------------------------------------------


def spectral_norm(L: ArrayLike | Matrix) -> float:
    """``||L||_2``, the largest singular value (dense: LAPACK SVD; sparse: ``svds``)."""
    if _is_sparse(L):
        mat = sp.csr_array(L, dtype=float)
        if min(mat.shape) <= 2:
            return float(np.linalg.norm(mat.toarray(), 2))
        s = spla.svds(mat, k=1, return_singular_vectors=False, tol=1e-12, random_state=0)
        return float(s[0])
    return float(np.linalg.norm(np.asarray(L, dtype=float), 2))


def mu_bound(L: ArrayLike | Matrix, zeta: ArrayLike) -> float:
    """Upper bound on the coupling gain: ``mu < 2 a(L) / (zeta_M ||L||_2^2)``.

    Arsal et al. (2024), Theorem 1 (the condition that makes ``kappa > 0`` in the
    proof, steps (37)-(38)); ``zeta_M = max_i zeta_i`` and ``||L||`` the spectral
    norm. ``zeta`` must be a positive left null vector of ``L``; its *scale*
    matters: ``zeta -> c zeta`` gives ``mu_bound -> mu_bound / c``.
    """
    mat = check_laplacian(L)
    z = _check_zeta(mat, zeta)
    a = algebraic_connectivity(mat, z)
    return 2.0 * a / (float(z.max()) * spectral_norm(mat) ** 2)


def kappa(mu: float, L: ArrayLike | Matrix, zeta: ArrayLike) -> float:
    """``kappa = 2 mu a(L) - mu^2 zeta_M ||L||_2^2`` (Arsal et al. (2024), Theorem 1).

    Positive exactly for ``0 < mu < mu_bound(L, zeta)``; largest at
    :func:`kappa_optimal_mu`. Scaling: ``kappa(mu / c, L, c zeta) = kappa(mu, L,
    zeta) / c``. ``ValueError`` if ``mu <= 0``.
    """
    m = check_positive(mu, "mu")
    mat = check_laplacian(L)
    z = _check_zeta(mat, zeta)
    a = algebraic_connectivity(mat, z)
    return 2.0 * m * a - m**2 * float(z.max()) * spectral_norm(mat) ** 2


def kappa_optimal_mu(L: ArrayLike | Matrix, zeta: ArrayLike) -> float:
    """``mu* = a(L) / (zeta_M ||L||^2)`` = half of :func:`mu_bound`, maximising ``kappa``."""
    return 0.5 * mu_bound(L, zeta)


# ----------------------------------------------------------------------------------------------
# topology recovery from a published zeta
# ----------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class IntegerDirection:
    """An exact integer direction ``w`` for a rounded vector ``zeta``: ``zeta ~ c w``.

    ``scale_interval`` holds every ``c`` with ``|c w_i - zeta_i| <= tol`` for all ``i``.
    """

    weights: tuple[int, ...]
    scale_interval: tuple[float, float]
    tol: float

    @property
    def as_fractions(self) -> tuple[Fraction, ...]:
        """``w / ||w||_2`` when rational, else ``w / sum(w)``, as exact fractions."""
        sq = sum(x * x for x in self.weights)
        root = math.isqrt(sq)
        den = root if root * root == sq else sum(self.weights)
        return tuple(Fraction(x, den) for x in self.weights)


def _decimals(x: float) -> int:
    text = repr(float(x))
    if "e" in text or "E" in text:
        mant, exp = text.lower().split("e")
        frac = mant.split(".")[1] if "." in mant else ""
        return max(0, len(frac.rstrip("0")) - int(exp))
    frac = text.split(".")[1] if "." in text else ""
    return len(frac.rstrip("0"))


def integer_direction(
    zeta: ArrayLike, *, tol: float | None = None, max_weight: int = 10_000
) -> IntegerDirection:
    """Smallest positive integer vector ``w`` with ``zeta = c w`` up to rounding.

    A published ``zeta`` is rounded (e.g. to 4 decimals), so the exact direction is
    recovered as the integer vector ``w`` with the smallest minimum entry
    ``q = 1, 2, ...`` for which some scale ``c`` fits every entry:
    ``|c w_i - zeta_i| <= tol`` (an interval intersection, so the test is exact).
    Candidates are ``w = round(q zeta / min(zeta))``. ``tol`` defaults to half a
    unit of the last published decimal (``0.5e-4`` for 4 decimals, inferred from
    the shortest ``repr`` of the entries), at least ``4 eps max|zeta|``; integer-valued
    input (e.g. ``[7, 3, 3, 6, 5, 4]``) is taken as exact.

    >>> integer_direction([0.5833, 0.25, 0.25, 0.5, 0.4167, 0.3333]).weights
    (7, 3, 3, 6, 5, 4)
    """
    z = as_vector(zeta, "zeta")
    if np.any(z <= 0):
        raise ValueError("zeta must be strictly positive")
    if tol is None:
        d = max(_decimals(x) for x in z)
        exact = 4 * np.finfo(float).eps * float(z.max())
        # integer-valued input is an exact direction, not a vector "rounded to 0 decimals"
        tol = exact if d == 0 else max(0.5 * 10.0 ** (-d), exact)
    h = check_positive(tol, "tol", allow_zero=True)
    ratios = z / z.min()
    for q in range(1, max_weight + 1):
        w = np.rint(q * ratios).astype(np.int64)
        if np.any(w <= 0) or math.gcd(*w.tolist()) != 1:
            continue
        lo = float(np.max((z - h) / w))
        hi = float(np.min((z + h) / w))
        if lo <= hi:
            return IntegerDirection(tuple(int(x) for x in w), (lo, hi), h)
    raise ValueError(
        f"no integer direction with entries <= {max_weight} * max/min fits zeta to within {h:g}"
    )


@dataclass(frozen=True)
class LeftNullGraphs:
    """All 0/1 digraphs whose left null vector is proportional to given integer weights.

    Behaves like the list of adjacency matrices (``len``, iteration, indexing).

    Attributes
    ----------
    weights
        The exact integer direction ``w`` (``zeta`` proportional to ``w``).
    direction
        How ``w`` was recovered from the floats (:func:`integer_direction`).
    graphs
        The returned adjacency matrices (``int8``, ``n x n``), strongly connected
        ones only if so requested, in increasing order of their edge bit masks.
    n_solutions
        Number of 0/1 matrices with ``w^T L = 0``, including ``A = 0``.
    n_strongly_connected
        How many of them are strongly connected (those have a positive
        ``zeta`` proportional to ``w``; the others only satisfy ``w^T L = 0``).
    """

    weights: tuple[int, ...]
    direction: IntegerDirection | None
    graphs: list[NDArray[np.int8]] = field(repr=False)
    n_solutions: int
    n_strongly_connected: int
    strongly_connected_only: bool

    def __len__(self) -> int:
        return len(self.graphs)

    def __iter__(self) -> Iterator[NDArray[np.int8]]:
        return iter(self.graphs)

    def __getitem__(self, index: int) -> NDArray[np.int8]:
        return self.graphs[index]


def _half_sums(contrib: NDArray[np.int64]) -> NDArray[np.int64]:
    """All subset sums of the rows of ``contrib`` (``2^k`` of them), subset ``s`` = bits of ``s``."""
    sums = np.zeros(1, dtype=np.int64)
    for c in contrib:
        sums = np.concatenate([sums, sums + c])
    return sums


def _strongly_connected_batch(adj: NDArray[np.int8]) -> NDArray[np.bool_]:
    """Strong connectivity of a stack ``(k, n, n)`` of 0/1 digraphs by transitive closure.

    ``R = (I + A)^(2^t) > 0`` with ``2^t >= n - 1`` (repeated boolean squaring) is the
    reachability relation; strongly connected iff ``R`` has no zero. Vectorised over
    the stack (``k n^3 log n``); tested against :func:`is_strongly_connected`.
    """
    k, n, _ = adj.shape
    reach = (adj > 0) | np.eye(n, dtype=bool)[None]
    steps = max(1, math.ceil(math.log2(max(n - 1, 1))))
    for _ in range(steps):
        reach = np.matmul(reach.astype(np.int32), reach.astype(np.int32)) > 0
    return np.asarray(reach.all(axis=(1, 2)))


def graphs_with_left_null_vector(
    zeta: ArrayLike,
    *,
    strongly_connected: bool = True,
    tol: float | None = None,
    max_weight: int = 10_000,
) -> LeftNullGraphs:
    """Every 0/1 digraph on ``n <= 7`` nodes whose left null vector is proportional to ``zeta``.

    Used to recover an unpublished graph from its published ``zeta`` (Arsal et al.
    (2024), Fig. 1 / Lemma 1). Steps:

    1. ``zeta`` (floats, rounded) -> exact integer direction ``w``
       (:func:`integer_direction`; e.g. ``[0.5833 0.25 0.25 0.5 0.4167 0.3333] ->
       [7,3,3,6,5,4]``, i.e. ``zeta = w/12``).
    2. ``w^T L = 0`` is ``n`` integer linear equations in the ``n(n-1)`` binary
       ``a_ij``: column ``j`` reads ``w_j sum_k a_jk = sum_i w_i a_ij``; equivalently
       each edge ``a_ij = 1`` adds ``w_i (e_i - e_j)`` to a residual that must end at 0.
    3. Meet in the middle: the edge variables are split in two halves; all
       ``2^(n(n-1)/2)`` partial residuals of each half are formed with numpy (as
       int64 keys, mixed radix), and pairs with opposite residuals are joined by
       sorting and ``searchsorted``. Cost ``O(2^(n(n-1)/2))`` instead of
       ``2^(n(n-1))`` (n = 6: 2 x 32768 instead of 1.07e9).
    4. Optionally keep only strongly connected solutions (only those have a
       *positive* ``zeta``, unique up to scale).

    ``zeta`` may be an exact integer/rational vector too (then ``tol`` is tiny).
    """
    direction = integer_direction(zeta, tol=tol, max_weight=max_weight)
    w = np.asarray(direction.weights, dtype=np.int64)
    n = w.size
    if n < 2 or n > 7:
        raise ValueError(f"enumeration supports 2 <= n <= 7 nodes, got n = {n}")
    pairs = [(i, j) for i in range(n) for j in range(n) if i != j]
    contrib = np.zeros((len(pairs), n), dtype=np.int64)
    for e, (i, j) in enumerate(pairs):  # a_ij = 1 adds w_i (e_i - e_j)
        contrib[e, i] += w[i]
        contrib[e, j] -= w[i]
    # components are bounded by (n-1) max w + sum w; the last is minus the sum of the others
    bound = int((n - 1) * w.max() + w.sum())
    radix = 2 * bound + 1
    if radix ** (n - 1) >= 2**62:
        raise ValueError("weights too large for int64 residual keys; reduce the integer weights")
    powers = np.array([radix**k for k in range(n - 1)], dtype=np.int64)
    keys = contrib[:, : n - 1] @ powers  # linear and injective on bounded residuals
    half = len(pairs) // 2
    k1 = _half_sums(keys[:half])
    k2 = _half_sums(keys[half:])
    order = np.argsort(k1, kind="stable")
    k1_sorted = k1[order]
    left = np.searchsorted(k1_sorted, -k2, side="left")
    right = np.searchsorted(k1_sorted, -k2, side="right")
    counts = right - left
    idx2 = np.repeat(np.arange(k2.size), counts)
    starts = np.repeat(left, counts)
    offsets = np.arange(idx2.size) - np.repeat(np.cumsum(counts) - counts, counts)
    idx1 = order[starts + offsets]
    n_var = len(pairs)
    bits = np.zeros((idx1.size, n_var), dtype=np.int8)
    for b in range(half):
        bits[:, b] = (idx1 >> b) & 1
    for b in range(n_var - half):
        bits[:, half + b] = (idx2 >> b) & 1
    adj = np.zeros((idx1.size, n, n), dtype=np.int8)
    rows = np.array([p[0] for p in pairs])
    cols = np.array([p[1] for p in pairs])
    adj[:, rows, cols] = bits
    # canonical order: by the edge bit mask (variable e <-> bit e; n(n-1) <= 42 bits)
    masks = idx1.astype(np.int64) | (idx2.astype(np.int64) << half)
    adj = adj[np.argsort(masks, kind="stable")]
    strong = _strongly_connected_batch(adj) if adj.size else np.zeros(0, dtype=bool)
    chosen = adj[strong] if strongly_connected else adj
    return LeftNullGraphs(
        weights=tuple(int(x) for x in w),
        direction=direction,
        graphs=[g for g in chosen],
        n_solutions=int(adj.shape[0]),
        n_strongly_connected=int(strong.sum()),
        strongly_connected_only=strongly_connected,
    )


def edge_list(adjacency: ArrayLike) -> list[tuple[int, int]]:
    """Edges ``(i, j)`` with ``a_ij > 0`` (i receives from j), 1-based as in the papers."""
    adj = np.asarray(validate_adjacency(adjacency))
    return [(int(i) + 1, int(j) + 1) for i, j in np.argwhere(adj > 0)]


def connectivity_table(
    graphs: Sequence[ArrayLike] | LeftNullGraphs,
    *,
    definitions: Mapping[str, Callable[[Any], float]] | None = None,
    normalization: Normalization = "l2",
) -> list[dict[str, Any]]:
    """Evaluate every algebraic-connectivity definition on every graph (to match a published value).

    One row per graph: ``index``, ``edges`` (1-based ``(i, j)``: i receives from j),
    ``n_edges``, one column per definition in ``definitions`` (default
    :data:`CONNECTIVITY_DEFINITIONS`), ``norm_L`` (``||L||_2``), ``zeta_M`` (with
    ``zeta`` normalised as ``normalization``; the published Arsal ``zeta`` is
    ``"l2"``), ``mu_bound`` (Arsal et al. (2024), Thm 1, with Yu's ``a(L)``) and
    ``mu_star`` (the kappa-optimal gain). Graphs must be strongly connected.
    """
    defs = CONNECTIVITY_DEFINITIONS if definitions is None else definitions
    table: list[dict[str, Any]] = []
    for index, adjacency in enumerate(graphs):
        adj = np.asarray(validate_adjacency(adjacency), dtype=float)
        L = np.asarray(laplacian(adj))
        zeta = left_null_vector(L, normalization)
        norm = spectral_norm(L)
        row: dict[str, Any] = {
            "index": index,
            "edges": edge_list(adj),
            "n_edges": int(np.count_nonzero(adj)),
        }
        for name, func in defs.items():
            row[name] = float(func(L))
        row["norm_L"] = norm
        row["zeta_M"] = float(zeta.max())
        bound = mu_bound(L, zeta)
        row["mu_bound"] = bound
        row["mu_star"] = 0.5 * bound
        table.append(row)
    return table


def matching_rows(
    table: Sequence[Mapping[str, Any]],
    value: float,
    *,
    decimals: int = 4,
    columns: Sequence[str] | None = None,
) -> list[tuple[int, str, float]]:
    """``(row index, column, value)`` for every table entry that rounds to ``value``.

    Rounding is to ``decimals`` places, as published numbers are; a match is
    ``|x - value| <= 0.5 * 10^-decimals``.
    """
    half = 0.5 * 10.0 ** (-decimals)
    out: list[tuple[int, str, float]] = []
    for row in table:
        cols = (
            columns if columns is not None else [c for c, v in row.items() if isinstance(v, float)]
        )
        for c in cols:
            x = row[c]
            if abs(x - value) <= half + 1e-12:
                out.append((int(row["index"]), c, float(x)))
    return out


# ----------------------------------------------------------------------------------------------
# edge lists, balanced digraphs and the mirror graph (Olfati-Saber & Murray 2004)
# ----------------------------------------------------------------------------------------------


def adjacency_from_edges(
    edges: Sequence[Sequence[float]],
    *,
    direction: EdgeDirection,
    n: int | None = None,
    base: int = 1,
) -> FloatArray:
    """Dense adjacency (the library's receive convention) from an edge list.

    Each edge is ``(i, j)`` or ``(i, j, weight)`` (weight 1 if omitted), node labels
    ``base, base + 1, ...`` (``base = 1`` as in the papers and :func:`edge_list`).
    ``direction`` says how a pair reads -- it is required, because both readings are
    in use:

    * ``"receives-from"``: agent ``i`` receives from ``j`` (edge ``j -> i``), so
      ``a_ij = weight``: the convention of :func:`edge_list`, and
      ``adjacency_from_edges(edge_list(A), direction="receives-from", n=len(A))``
      returns ``A`` for a 0/1 matrix;
    * ``"sends-to"``: ``i`` sends to ``j`` (edge ``i -> j``, the usual ``(tail, head)``
      list of graph software), so ``a_ji = weight``;
    * ``"undirected"``: both ``a_ij`` and ``a_ji`` are set.

    ``n`` is the number of agents (default: the largest label). Raises ``ValueError``
    for a malformed edge, a label outside ``[base, base + n)``, a self-loop, a
    non-positive or non-finite weight, or an edge listed twice.
    """
    if direction not in ("receives-from", "sends-to", "undirected"):
        raise ValueError(
            f"direction must be 'receives-from', 'sends-to' or 'undirected', got {direction!r}"
        )
    if base not in (0, 1):
        raise ValueError(f"base must be 0 or 1, got {base!r}")
    parsed: list[tuple[int, int, float]] = []
    for k, e in enumerate(edges):
        if isinstance(e, str | bytes) or not isinstance(e, Sequence) or len(e) not in (2, 3):
            raise ValueError(f"edge {k} must be (i, j) or (i, j, weight), got {e!r}")
        i, j = e[0], e[1]
        if not all(
            isinstance(v, int | np.integer) or (isinstance(v, float) and float(v).is_integer())
            for v in (i, j)
        ) or isinstance(i, bool) or isinstance(j, bool):
            raise ValueError(f"edge {k}: node labels must be integers, got {e!r}")
        w = float(e[2]) if len(e) == 3 else 1.0
        if not math.isfinite(w) or w <= 0:
            raise ValueError(f"edge {k}: weight must be finite and > 0, got {w}")
        parsed.append((int(i) - base, int(j) - base, w))
    if n is None:
        if not parsed:
            raise ValueError("an empty edge list needs n (the number of agents)")
        n = 1 + max(max(i, j) for i, j, _ in parsed)
    if not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    adj = np.zeros((int(n), int(n)))
    for k, (i, j, w) in enumerate(parsed):
        for v in (i, j):
            if not 0 <= v < n:
                raise ValueError(
                    f"edge {k}: node {v + base} outside {base}..{n - 1 + base} (n = {n}, base = {base})"
                )
        if i == j:
            raise ValueError(f"edge {k}: self-loop at node {i + base}; a_ii must be 0")
        pairs = {"receives-from": [(i, j)], "sends-to": [(j, i)], "undirected": [(i, j), (j, i)]}
        for r, c in pairs[direction]:
            if adj[r, c] != 0:
                raise ValueError(f"edge {k}: the edge between {i + base} and {j + base} is listed twice")
            adj[r, c] = w
    return adj


def is_balanced(adjacency: ArrayLike | Matrix, *, rtol: float = LAPLACIAN_RTOL) -> bool:
    """True iff every agent's in-degree equals its out-degree, ``sum_j a_ij = sum_j a_ji``.

    Olfati-Saber & Murray (2004), Sec. II: equivalently ``1^T L = 0`` (``1`` is also a
    left null vector of ``L``), the condition under which ``x' = -L x`` reaches the
    *average* consensus. Degrees are compared to ``rtol * max(1, max degree)`` (the
    row-sum tolerance of :data:`LAPLACIAN_RTOL`). Every undirected graph is balanced.
    Dense or ``scipy.sparse``.
    """
    adj = validate_adjacency(adjacency)
    if _is_sparse(adj):
        ind = np.asarray(adj.sum(axis=1)).ravel()
        outd = np.asarray(adj.sum(axis=0)).ravel()
    else:
        arr = np.asarray(adj)
        ind, outd = arr.sum(axis=1), arr.sum(axis=0)
    scale = max(1.0, float(np.max(ind)), float(np.max(outd)))
    return bool(np.max(np.abs(ind - outd)) <= rtol * scale)


def mirror_laplacian(adjacency: ArrayLike | Matrix, *, require_balanced: bool = True) -> FloatArray:
    """Laplacian of the mirror graph, ``L_s = (L + L^T)/2`` (dense).

    Olfati-Saber & Murray (2004), Sec. on the mirror graph (Thm. 7 there): the mirror
    of a digraph has the weights ``(a_ij + a_ji)/2``; its Laplacian is
    ``(L + L^T)/2`` exactly when the digraph is balanced (otherwise ``(L + L^T)/2``
    has non-zero row sums and is no Laplacian at all). So the default raises
    ``ValueError`` for a digraph that is not balanced; ``require_balanced=False``
    returns the Laplacian of the mirror graph ``laplacian((A + A^T)/2)`` for any digraph
    (which then differs from ``(L + L^T)/2``).
    """
    adj = validate_adjacency(adjacency)
    dense = adj.toarray() if _is_sparse(adj) else np.asarray(adj, dtype=float)
    if require_balanced and not is_balanced(dense):
        d = np.abs(dense.sum(axis=1) - dense.sum(axis=0))
        i = int(np.argmax(d))
        raise ValueError(
            f"the digraph is not balanced (agent {i + 1}: in-degree {dense[i].sum():.6g} != "
            f"out-degree {dense[:, i].sum():.6g}); (L + L^T)/2 is then not a Laplacian "
            "(pass require_balanced=False for the Laplacian of the mirror graph)"
        )
    mirror = 0.5 * (dense + dense.T)
    return np.asarray(np.diag(mirror.sum(axis=1)) - mirror, dtype=float)


def mirror_lambda2(adjacency: ArrayLike | Matrix) -> float:
    """``lambda_2((L + L^T)/2)`` of a balanced digraph: its guaranteed consensus rate.

    Olfati-Saber & Murray (2004), Thm. 8 (with the mirror graph of Thm. 7): on a
    balanced digraph whose mirror graph is connected, the disagreement
    ``delta = x - mean(x) 1`` of ``x' = -L x`` satisfies
    ``|delta(t)| <= exp(-lambda_2(L_s) t) |delta(0)|`` for every ``t >= 0``: with
    ``V = |delta|^2``, ``V' = -2 delta^T L_s delta <= -2 lambda_2(L_s) V`` because
    ``delta perp 1`` and ``1`` spans the null space of ``L_s``. Raises ``ValueError``
    if the digraph is not balanced (the statement needs ``1^T L = 0``). Dense.
    """
    Ls = mirror_laplacian(adjacency)
    if Ls.shape[0] < 2:
        raise ValueError("lambda_2 needs at least 2 agents")
    return float(sla.eigvalsh(Ls)[1])


def laplacian_eigenvalues(
    adjacency: ArrayLike | Matrix, *, require_spanning_tree: bool = True
) -> NDArray[np.complex128]:
    """The non-zero-mode eigenvalues ``lambda_2, ..., lambda_n`` of ``L`` (sorted by real part).

    These are the eigenvalues of the reduced Laplacian (``spec(L) = {0} U spec(Lbar)``,
    Fan et al., eq. (4-1)), i.e. the ``lambda`` of the decoupled consensus-error modes
    ``x' = A x - lambda B K x(t - tau)`` (:mod:`consensus_verify.delay`). Complex for a
    digraph; real for an undirected graph. Raises ``ValueError`` if the graph has no
    directed spanning tree (then ``0`` is a repeated eigenvalue and no protocol of this
    form reaches consensus), unless ``require_spanning_tree=False``.
    """
    adj = validate_adjacency(adjacency)
    dense = adj.toarray() if _is_sparse(adj) else np.asarray(adj, dtype=float)
    if dense.shape[0] < 2:
        raise ValueError("a network needs at least 2 agents")
    if require_spanning_tree and not has_spanning_tree(dense):
        raise ValueError(
            "the graph has no directed spanning tree: 0 is a repeated Laplacian eigenvalue and "
            "no consensus protocol u_i = K sum_j a_ij (x_j - x_i) reaches consensus"
        )
    ev = np.linalg.eigvals(reduced_laplacian(laplacian(dense)))
    out: NDArray[np.complex128] = np.asarray(ev, dtype=np.complex128)
    return out[np.lexsort((out.imag, out.real))]
