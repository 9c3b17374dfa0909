"""Hypothesis strategies for consensus-control test suites.

Import them into your own tests::

    from hypothesis import given
    from consensus_verify.testing.strategies import digraphs, plants

    @given(digraphs(kind="strongly_connected"), plants(stability="critical"))
    def test_something(adjacency, plant):
        A, B, C = plant
        ...

Design rules shared by every strategy here:

* **Construction, not rejection.** Each strategy *builds* an object with the
  promised property (a strongly connected digraph is the union of an
  out-arborescence and an in-arborescence of one root; a plant is
  ``S J S^{-1}`` with a chosen real Jordan form ``J``), so no example is thrown
  away and hypothesis never reports ``filter_too_much``.
* **Small readable counterexamples.** Everything is drawn from small integers
  or from short lists of simple floats whose *first* entry is the simplest, so
  a failing example shrinks to e.g. a bidirectional star with unit weights, or
  to ``A = diag(-1, ..., -1)``.
* **Numerically sane.** Plant similarity transforms have a documented bound on
  their condition number (see :func:`plants`).

Conventions: an adjacency matrix has ``a_ij > 0`` when agent ``i`` *receives*
from agent ``j`` (row ``i`` lists the in-neighbours of ``i``), zero diagonal,
as in :mod:`consensus_verify.graphs`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, NamedTuple

import numpy as np
from hypothesis import strategies as st
from hypothesis.strategies import DrawFn, SearchStrategy
from numpy.typing import NDArray

from consensus_verify._validation import check_finite_scalar

__all__ = [
    "Plant",
    "GraphKind",
    "Stability",
    "EigenType",
    "digraphs",
    "plants",
    "delays",
    "delay_ranges",
    "loss_rates",
    "delay_cases",
    "rotating_plants",
    "TriggerParameters",
    "trigger_parameters",
    "similarity_condition_bound",
    "STABLE_REAL_PARTS",
    "UNSTABLE_REAL_PARTS",
    "IMAGINARY_PARTS",
]

FloatArray = NDArray[np.float64]
GraphKind = Literal["strongly_connected", "rooted", "undirected", "complete", "any"]
Stability = Literal["stable", "critical", "unstable", "any"]
EigenType = Literal["real", "complex", "repeated", "any"]

_GRAPH_KINDS = ("strongly_connected", "rooted", "undirected", "complete", "any")
_STABILITIES = ("stable", "critical", "unstable", "any")
_EIGEN_TYPES = ("real", "complex", "repeated", "any")

#: Real parts used for stable eigenvalues (first = the value examples shrink to).
STABLE_REAL_PARTS: tuple[float, ...] = (-1.0, -2.0, -0.5, -3.0, -1.5)
#: Real parts used for unstable eigenvalues.
UNSTABLE_REAL_PARTS: tuple[float, ...] = (1.0, 0.5, 2.0)
#: Imaginary parts of complex pairs sigma +- i omega.
IMAGINARY_PARTS: tuple[float, ...] = (1.0, 2.0, 0.5)
#: Edge weights of weighted digraphs (integers 1..5, shrinking to 1).
_MAX_WEIGHT = 5


class Plant(NamedTuple):
    """A linear agent ``x' = A x + B u, y = C x`` (unpacks as ``A, B, C = plant``)."""

    A: FloatArray
    B: FloatArray
    C: FloatArray


def _check_sizes(lo: int, hi: int, name: str, minimum: int) -> None:
    if not (isinstance(lo, int | np.integer) and isinstance(hi, int | np.integer)):
        raise ValueError(f"min_{name} and max_{name} must be integers, got {lo!r}, {hi!r}")
    if lo < minimum:
        raise ValueError(f"min_{name} must be >= {minimum}, got {lo}")
    if hi < lo:
        raise ValueError(f"max_{name} = {hi} must be >= min_{name} = {lo}")


# ----------------------------------------------------------------------------------------------
# digraphs
# ----------------------------------------------------------------------------------------------


def _ordering(draw: DrawFn, n: int, first: int | None = None) -> list[int]:
    """A node ordering; shrinks to ``0, 1, ..., n-1`` (with ``first`` moved to the front)."""
    rest = list(range(n)) if first is None else [k for k in range(n) if k != first]
    perm = list(draw(st.permutations(rest)))
    return perm if first is None else [first, *perm]


def _earlier(draw: DrawFn, k: int) -> int:
    """An index in ``0..k-1``, shrinking to 0."""
    return int(draw(st.integers(0, k - 1)))


def _extra_edges(draw: DrawFn, n: int) -> NDArray[np.bool_]:
    """An ``n x n`` boolean mask with a False diagonal; shrinks to all False."""
    flags = draw(st.lists(st.booleans(), min_size=n * (n - 1), max_size=n * (n - 1)))
    mask = np.zeros((n, n), dtype=bool)
    mask[~np.eye(n, dtype=bool)] = flags
    return mask


def _arborescence_pair(draw: DrawFn, nodes: Sequence[int], adj: NDArray[np.bool_]) -> None:
    """Make ``nodes`` strongly connected: out-tree plus in-tree of ``nodes[0]`` (in place).

    Every strongly connected digraph contains such a pair (a BFS out-tree and a
    BFS in-tree of any root), so together with arbitrary extra edges this
    construction reaches every strongly connected digraph.
    """
    k = len(nodes)
    if k < 2:
        return
    out_order = [nodes[i] for i in _ordering(draw, k, first=0)]
    for idx in range(1, k):  # parent -> child: child receives from parent
        child, parent = out_order[idx], out_order[_earlier(draw, idx)]
        adj[child, parent] = True
    in_order = [nodes[i] for i in _ordering(draw, k, first=0)]
    for idx in range(1, k):  # node -> successor: successor receives from node
        node, succ = in_order[idx], in_order[_earlier(draw, idx)]
        adj[succ, node] = True


@st.composite
def _digraph(draw: DrawFn, min_nodes: int, max_nodes: int, kind: str, weighted: bool) -> FloatArray:
    n = draw(st.integers(min_nodes, max_nodes))
    adj = np.zeros((n, n), dtype=bool)
    off = ~np.eye(n, dtype=bool)
    if kind == "complete":
        adj = off.copy()
    elif kind == "any":
        adj = _extra_edges(draw, n)
    elif kind == "strongly_connected":
        _arborescence_pair(draw, list(range(n)), adj)
        adj |= _extra_edges(draw, n)
    elif kind == "undirected":
        order = _ordering(draw, n)
        for idx in range(1, n):
            child, parent = order[idx], order[_earlier(draw, idx)]
            adj[child, parent] = adj[parent, child] = True
        extra = _extra_edges(draw, n)
        upper = np.triu(extra, 1)
        adj |= upper | upper.T
    else:  # rooted: source component S (strongly connected, no edges into it), then the rest
        order = _ordering(draw, n)
        s = int(draw(st.integers(1, n - 1)))
        source = order[:s]
        _arborescence_pair(draw, source, adj)
        for idx in range(s, n):  # BFS-like out-tree: each later node hears an earlier one
            adj[order[idx], order[_earlier(draw, idx)]] = True
        extra = _extra_edges(draw, n)
        in_source = np.zeros(n, dtype=bool)
        in_source[source] = True
        extra[np.ix_(in_source, ~in_source)] = False  # never an edge from outside into S
        adj |= extra
    if weighted:
        weights = draw(
            st.lists(
                st.integers(1, _MAX_WEIGHT),
                min_size=int(adj.sum()),
                max_size=int(adj.sum()),
            )
        )
        out = np.zeros((n, n))
        out[adj] = weights
        if kind == "undirected":  # keep it symmetric: copy the upper triangle down
            upper_w = np.triu(out, 1)
            out = upper_w + upper_w.T
        return out
    return adj.astype(float)


def digraphs(
    min_nodes: int = 2,
    max_nodes: int = 6,
    kind: GraphKind = "strongly_connected",
    weighted: bool = False,
) -> SearchStrategy[FloatArray]:
    """Adjacency matrices (float ``n x n``, zero diagonal, ``a_ij > 0``: i receives from j).

    Parameters
    ----------
    min_nodes, max_nodes
        Number of nodes ``n`` (inclusive); ``min_nodes >= 1`` (``>= 2`` for
        ``kind="rooted"``, which needs a node outside the root component).
    kind
        * ``"strongly_connected"`` -- the union of an out-arborescence and an
          in-arborescence of one root plus arbitrary extra edges. This reaches
          *every* strongly connected digraph (each one contains a BFS out-tree and
          in-tree of any node). Shrinks to a bidirectional star centred at node 0.
        * ``"rooted"`` -- has a directed spanning tree but is **not** strongly
          connected: a source component ``S`` (``1 <= |S| <= n-1``, itself built
          like ``"strongly_connected"``), every other node hears an earlier node,
          and extra edges are added anywhere except *into* ``S`` from outside, so no
          path ever returns to ``S``. Every such digraph is reachable. Shrinks to
          an out-star from node 0.
        * ``"undirected"`` -- symmetric and connected: a random spanning tree plus
          symmetric extra edges (weights symmetric too). Shrinks to a star.
        * ``"complete"`` -- every off-diagonal edge present (weights, if any, need
          not be symmetric).
        * ``"any"`` -- every off-diagonal entry independently present or not;
          includes disconnected graphs and ``A = 0``. Shrinks to ``A = 0``.
    weighted
        ``False``: 0/1 entries. ``True``: each present edge gets an integer weight
        in ``1..5`` (shrinking to 1), returned as floats.

    The nodes are labelled by a random permutation (shrinking to the identity),
    so no structure is tied to node 0 except in shrunk examples.
    """
    if kind not in _GRAPH_KINDS:
        raise ValueError(f"kind must be one of {_GRAPH_KINDS}, got {kind!r}")
    _check_sizes(min_nodes, max_nodes, "nodes", 2 if kind == "rooted" else 1)
    return _digraph(int(min_nodes), int(max_nodes), kind, bool(weighted))


# ----------------------------------------------------------------------------------------------
# plants
# ----------------------------------------------------------------------------------------------


class _Block(NamedTuple):
    """One block of the real Jordan form: a real Jordan chain or a complex pair."""

    real: float
    imag: float  # 0 for a real block
    size: int  # chain length for real blocks; 2 for a complex pair


def _block_matrix(block: _Block) -> FloatArray:
    if block.imag != 0.0:
        s, w = block.real, block.imag
        return np.array([[s, w], [-w, s]])
    return block.real * np.eye(block.size) + np.eye(block.size, k=1)


def similarity_condition_bound(n: int) -> float:
    """Upper bound on ``cond_2(S)`` for the similarity ``S`` used by :func:`plants` at size ``n``.

    ``S = H (I + U)`` with ``H`` a Householder reflection (orthogonal) and ``U``
    zero except for its first superdiagonal, entries in ``{-1, 0, 1}``. The
    inverse of the unit bidiagonal ``I + U`` has entries that are products of
    superdiagonal entries, hence in ``{-1, 0, 1}`` and zero below the diagonal, so
    ``||S||_F <= sqrt(2n - 1)`` and ``||S^{-1}||_F <= sqrt(n(n+1)/2)`` and

        cond_2(S) <= ||S||_F ||S^{-1}||_F <= sqrt((2n - 1) n (n + 1) / 2)

    (e.g. 8.4 for n = 4, 15.6 for n = 6).
    """
    return float(np.sqrt((2 * n - 1) * n * (n + 1) / 2))


def _real_part_choices(stability: str) -> tuple[float, ...]:
    if stability == "stable":
        return STABLE_REAL_PARTS
    if stability == "critical":
        return (*STABLE_REAL_PARTS, 0.0)
    return (*STABLE_REAL_PARTS, 0.0, *UNSTABLE_REAL_PARTS)


def _forced_real_parts(stability: str) -> tuple[float, ...]:
    """Real parts allowed for the first block, which carries the stability requirement."""
    if stability == "critical":
        return (0.0,)
    if stability == "unstable":
        return UNSTABLE_REAL_PARTS
    return _real_part_choices(stability)


def _draw_blocks(
    draw: DrawFn, n: int, stability: str, eigen: str, allow_diag_repeat: int
) -> list[_Block]:
    """Real Jordan blocks of total size n satisfying the stability and eigenvalue type."""
    forced = _forced_real_parts(stability)
    rest = _real_part_choices("any" if stability == "unstable" else stability)
    blocks: list[_Block] = []
    size = 0
    first = True

    def real_part() -> float:
        nonlocal first
        choices = forced if first else rest
        first = False
        return float(draw(st.sampled_from(choices)))

    if eigen == "complex":
        blocks.append(_Block(real_part(), float(draw(st.sampled_from(IMAGINARY_PARTS))), 2))
        size = 2
    elif eigen == "repeated":
        mult = int(draw(st.integers(2, n)))
        value = real_part()
        jordan = mult > allow_diag_repeat or draw(st.booleans())
        if jordan:
            blocks.append(_Block(value, 0.0, mult))
        else:
            blocks.extend(_Block(value, 0.0, 1) for _ in range(mult))
        size = mult
    while size < n:
        kinds = ["real"]
        if eigen == "any" and n - size >= 2:
            kinds.append("complex")
        kind = draw(st.sampled_from(kinds))
        if kind == "complex":
            blocks.append(_Block(real_part(), float(draw(st.sampled_from(IMAGINARY_PARTS))), 2))
            size += 2
        else:
            blocks.append(_Block(real_part(), 0.0, 1))
            size += 1
    return blocks


def _entry_pattern(
    draw: DrawFn,
    blocks: Sequence[_Block],
    width: int,
    *,
    rows: bool,
    structured: bool,
) -> FloatArray:
    """Input matrix ``B_J`` (rows=True) or output matrix ``C_J`` (rows=False) in Jordan coordinates.

    With ``structured=True`` the Hautus test is satisfied by construction: blocks
    sharing an eigenvalue get independent unit vectors ``e_0, e_1, ...`` at their
    entry positions (last row of a Jordan chain for inputs, first column for
    outputs; for a complex pair both rows/columns are set to ``(0, e_k)`` /
    ``(e_k, 0)``), and a lone block gets ``e_0`` if its random entry is zero.
    """
    n = sum(b.size for b in blocks)
    mat = np.array(
        draw(st.lists(st.integers(-2, 2), min_size=n * width, max_size=n * width)), dtype=float
    ).reshape(n, width)
    if not structured:
        return mat if rows else mat.T
    groups: dict[tuple[float, float], list[int]] = {}
    starts = np.cumsum([0] + [b.size for b in blocks[:-1]])
    for i, b in enumerate(blocks):
        groups.setdefault((b.real, abs(b.imag)), []).append(i)
    for members in groups.values():
        if len(members) > width:  # pragma: no cover - prevented by _draw_blocks
            raise AssertionError("more blocks share an eigenvalue than there are channels")
        for k, i in enumerate(members):
            b, start = blocks[i], int(starts[i])
            unit = np.zeros(width)
            unit[k] = 1.0
            if b.imag != 0.0:
                # inputs: left eigenvector (1, -i) sees b1 - i b2; outputs: right eigenvector
                # (1, i) sees c1 + i c2. Setting (0, e_k) / (e_k, 0) makes these +-i e_k, e_k.
                if rows:
                    if len(members) > 1 or not mat[start : start + 2].any():
                        mat[start] = 0.0
                        mat[start + 1] = unit
                elif len(members) > 1 or not mat[start : start + 2].any():
                    mat[start] = unit
                    mat[start + 1] = 0.0
            else:
                pos = start + b.size - 1 if rows else start
                if len(members) > 1 or not mat[pos].any():
                    mat[pos] = unit
    return mat if rows else mat.T


@st.composite
def _similarity(draw: DrawFn, n: int) -> tuple[FloatArray, FloatArray]:
    """``S = H (I + U)`` and its inverse; see :func:`similarity_condition_bound`."""
    v = np.array(draw(st.lists(st.integers(-1, 2), min_size=n, max_size=n)), dtype=float)
    if v.any():
        house = np.eye(n) - 2.0 * np.outer(v, v) / float(v @ v)
    else:
        house = np.eye(n)
    sup = np.array(draw(st.lists(st.integers(-1, 1), min_size=n - 1, max_size=n - 1)), dtype=float)
    upper = np.eye(n) + np.diag(sup, k=1)
    # (I + U)^{-1} for unit upper bidiagonal: entries (i, j>=i) = prod_{k=i}^{j-1} (-sup_k)
    inv_upper = np.eye(n)
    for i in range(n):
        for j in range(i + 1, n):
            inv_upper[i, j] = inv_upper[i, j - 1] * (-sup[j - 1])
    s = house @ upper
    s_inv = inv_upper @ house.T
    return s, s_inv


@st.composite
def _plant(
    draw: DrawFn,
    states: tuple[int, int],
    inputs: tuple[int, int],
    outputs: tuple[int, int],
    stability: str,
    eigen: str,
    controllable: bool,
    observable: bool,
) -> Plant:
    lo = states[0]
    if eigen in ("complex", "repeated"):
        lo = max(lo, 2)
    n = int(draw(st.integers(lo, states[1])))
    m = int(draw(st.integers(*inputs)))
    p = int(draw(st.integers(*outputs)))
    # Largest number of equal-eigenvalue 1x1 blocks Hautus allows: one input/output channel each.
    limit = n
    if controllable:
        limit = min(limit, m)
    if observable:
        limit = min(limit, p)
    blocks = _draw_blocks(draw, n, stability, eigen, allow_diag_repeat=limit)
    if controllable or observable:
        blocks = _merge_excess(blocks, limit)
    jordan = np.zeros((n, n))
    pos = 0
    for b in blocks:
        jordan[pos : pos + b.size, pos : pos + b.size] = _block_matrix(b)
        pos += b.size
    b_j = _entry_pattern(draw, blocks, m, rows=True, structured=controllable)
    c_j = _entry_pattern(draw, blocks, p, rows=False, structured=observable)
    s, s_inv = draw(_similarity(n))
    a = s @ jordan @ s_inv
    return Plant(A=a, B=s @ b_j, C=c_j @ s_inv)


def _merge_excess(blocks: list[_Block], limit: int) -> list[_Block]:
    """Merge equal-eigenvalue blocks beyond ``limit`` into Jordan chains (keeps Hautus solvable).

    Coincidences of grid values (two 1x1 blocks at -1, two equal complex pairs)
    can create more blocks per eigenvalue than there are input/output channels;
    real ones are merged into a longer chain, surplus complex pairs get their
    imaginary part shifted by 1/4 (real part, hence stability, unchanged).
    """
    out: list[_Block] = []
    for b in blocks:
        same = [c for c in out if (c.real, abs(c.imag)) == (b.real, abs(b.imag))]
        if len(same) < limit:
            out.append(b)
        elif b.imag == 0.0:
            idx = out.index(same[-1])
            out[idx] = _Block(b.real, 0.0, out[idx].size + b.size)
        else:
            out.append(_Block(b.real, b.imag + 0.25 * len(same), 2))
    return out


def plants(
    min_states: int = 1,
    max_states: int = 4,
    min_inputs: int = 1,
    max_inputs: int = 2,
    min_outputs: int = 1,
    max_outputs: int = 2,
    stability: Stability = "any",
    eigenvalues: EigenType = "any",
    controllable: bool = False,
    observable: bool = False,
) -> SearchStrategy[Plant]:
    """Linear plants ``(A, B, C)`` with a prescribed spectrum, built as ``A = S J S^{-1}``.

    ``J`` is a real Jordan form whose blocks are drawn from small grids: real
    parts from :data:`STABLE_REAL_PARTS` (``-1, -2, -0.5, -3, -1.5``),
    ``0`` and :data:`UNSTABLE_REAL_PARTS` (``1, 0.5, 2``); complex pairs
    ``sigma +- i omega`` with ``omega`` in :data:`IMAGINARY_PARTS` and 2x2 blocks
    ``[[sigma, omega], [-omega, sigma]]``. ``S = H (I + U)`` (Householder reflection
    times a unit upper bidiagonal with entries in {-1, 0, 1}), so
    ``cond_2(S) <= similarity_condition_bound(n)`` (8.4 at n = 4); eigenvalues of
    ``A`` are the grid values up to round-off amplified by at most that factor
    (for simple eigenvalues; a Jordan chain of length k is sensitive to the
    k-th root of the perturbation, as always).

    Parameters
    ----------
    stability
        ``"stable"``: all real parts < 0 (from the stable grid). ``"critical"``:
        spectral abscissa exactly 0 -- at least one eigenvalue on the imaginary
        axis (a zero eigenvalue / integrator, or ``+- i omega`` when a complex
        block is forced), the others stable. Zero eigenvalues may form a Jordan
        chain (a double integrator, as in second-order consensus) when repeated
        eigenvalues are allowed. ``"unstable"``: at least one eigenvalue with
        real part > 0. ``"any"``: all of the above.
    eigenvalues
        ``"real"``: real spectrum. ``"complex"``: at least one complex pair (needs
        ``n >= 2``, so ``min_states`` is raised to 2). ``"repeated"``: one
        eigenvalue of multiplicity ``k >= 2`` (needs ``n >= 2``), as a single
        Jordan chain or ``k`` diagonal copies. ``"any"``: real or complex blocks
        (repeats may occur by coincidence).
    controllable, observable
        If True, ``(A, B)`` is controllable / ``(A, C)`` observable *by
        construction* (Hautus test on the Jordan form: equal-eigenvalue blocks get
        independent unit vectors at their entry rows/columns; more equal blocks
        than channels are merged into a Jordan chain). Otherwise ``B_J`` and
        ``C_J`` are random integer matrices with entries in ``-2..2`` (possibly 0).

    Shrinking: towards ``n = 1``, one input and output, ``J = -I`` (or the first
    value of the required class), ``S = I`` and zero/unit input and output maps.
    """
    _check_sizes(min_states, max_states, "states", 1)
    _check_sizes(min_inputs, max_inputs, "inputs", 1)
    _check_sizes(min_outputs, max_outputs, "outputs", 1)
    if stability not in _STABILITIES:
        raise ValueError(f"stability must be one of {_STABILITIES}, got {stability!r}")
    if eigenvalues not in _EIGEN_TYPES:
        raise ValueError(f"eigenvalues must be one of {_EIGEN_TYPES}, got {eigenvalues!r}")
    if eigenvalues in ("complex", "repeated") and max_states < 2:
        raise ValueError(f"eigenvalues={eigenvalues!r} needs max_states >= 2, got {max_states}")
    return _plant(
        (int(min_states), int(max_states)),
        (int(min_inputs), int(max_inputs)),
        (int(min_outputs), int(max_outputs)),
        stability,
        eigenvalues,
        bool(controllable),
        bool(observable),
    )


# ----------------------------------------------------------------------------------------------
# delays and rates
# ----------------------------------------------------------------------------------------------


def _bounds(lo: float, hi: float, name_lo: str, name_hi: str) -> tuple[float, float]:
    lo_f = check_finite_scalar(lo, name_lo)
    hi_f = check_finite_scalar(hi, name_hi)
    if not lo_f < hi_f:
        raise ValueError(f"{name_lo} = {lo_f} must be < {name_hi} = {hi_f}")
    return lo_f, hi_f


def _in_interval(x: float, lo: float, hi: float, closed_lo: bool, closed_hi: bool) -> bool:
    return (x >= lo if closed_lo else x > lo) and (x <= hi if closed_hi else x < hi)


def delays(
    lo: float, hi: float, closed_lo: bool = True, closed_hi: bool = True
) -> SearchStrategy[float]:
    """Delays in the interval from ``lo`` to ``hi`` (``0 <= lo < hi``), ends included as asked.

    First tries the simple values ``lo``, ``hi`` (if closed) and the points at
    1/2, 1/4, 3/4 of the interval -- the boundaries are where delay-dependent
    conditions usually break -- then arbitrary floats inside. Shrinks to ``lo``
    if it is included, else to the midpoint.
    """
    lo_f, hi_f = _bounds(lo, hi, "lo", "hi")
    if lo_f < 0:
        raise ValueError(f"lo must be >= 0 for a delay, got {lo_f}")
    simple = [lo_f] if closed_lo else []
    simple += [lo_f + f * (hi_f - lo_f) for f in (0.5, 0.25, 0.75)]
    if closed_hi:
        simple.append(hi_f)
    simple = [x for x in simple if _in_interval(x, lo_f, hi_f, closed_lo, closed_hi)]
    generic = st.floats(
        lo_f, hi_f, exclude_min=not closed_lo, exclude_max=not closed_hi, allow_nan=False
    )
    return st.one_of(st.sampled_from(simple), generic)


_FRACTIONS = (0.0, 0.5, 0.25, 0.75, 1.0)


@st.composite
def _delay_range(draw: DrawFn, lo: float, hi: float, min_width: float) -> tuple[float, float]:
    span = hi - lo
    slack = span - min_width
    start_frac = draw(st.one_of(st.sampled_from(_FRACTIONS), st.floats(0.0, 1.0)))
    a = lo + start_frac * slack
    width_frac = draw(st.one_of(st.sampled_from(_FRACTIONS[::-1]), st.floats(0.0, 1.0)))
    b = a + min_width + width_frac * (hi - a - min_width)
    b = min(max(b, a), hi)
    if b - a < min_width or b <= a:  # round-off at the ends: pin the range to a valid one
        a = max(lo, min(a, hi - min_width))
        b = hi if hi - a >= min_width else a + min_width
    if b <= a:
        a, b = lo, hi
    return float(a), float(b)


def delay_ranges(
    lo: float, hi: float, min_width: float = 0.0
) -> SearchStrategy[tuple[float, float]]:
    """Sub-intervals ``(a, b)`` with ``lo <= a < b <= hi`` and ``b - a >= min_width``.

    Built as ``a = lo + s (hi - lo - min_width)`` and ``b = a + min_width + t (hi -
    a - min_width)`` with ``s, t`` first from ``{0, 1/2, 1/4, 3/4, 1}``; shrinks to
    the whole interval ``(lo, hi)``. ``min_width`` must be ``< hi - lo`` (or
    ``= 0``, meaning just ``a < b``).
    """
    lo_f, hi_f = _bounds(lo, hi, "lo", "hi")
    width = check_finite_scalar(min_width, "min_width")
    if width < 0 or width > hi_f - lo_f:
        raise ValueError(f"min_width must lie in [0, hi - lo] = [0, {hi_f - lo_f}], got {width}")
    return _delay_range(lo_f, hi_f, width)


def loss_rates(lo: float = 0.0, hi: float = 1.0) -> SearchStrategy[float]:
    """Packet-loss (or arrival) probabilities strictly inside (0, 1), within ``[lo, hi]``.

    The ends ``lo``/``hi`` are included unless they are 0 or 1, which are always
    excluded (a rate of 0 or 1 makes the asynchronous-dynamics conditions
    degenerate). Tries 0.1, 0.5, 0.25, 0.9, 0.05 (those in range) first, then
    arbitrary floats; shrinks to the first simple value in range.
    """
    lo_f, hi_f = _bounds(lo, hi, "lo", "hi")
    if lo_f < 0.0 or hi_f > 1.0:
        raise ValueError(f"loss rates live in (0, 1); got lo = {lo_f}, hi = {hi_f}")
    closed_lo, closed_hi = lo_f > 0.0, hi_f < 1.0
    simple = [
        x for x in (0.1, 0.5, 0.25, 0.9, 0.05) if _in_interval(x, lo_f, hi_f, closed_lo, closed_hi)
    ]
    generic = st.floats(
        lo_f, hi_f, exclude_min=not closed_lo, exclude_max=not closed_hi, allow_nan=False
    )
    return st.one_of(st.sampled_from(simple), generic) if simple else generic


# ----------------------------------------------------------------------------------------------
# delay cases, fast rotation, trigger parameters
# ----------------------------------------------------------------------------------------------


@st.composite
def _delay_case(draw: DrawFn, T: float, max_m: int, random_range: bool) -> tuple[int, tuple[float, float]]:
    m = int(draw(st.integers(1, max_m)))
    lo, hi = (m - 1) * T, m * T
    if not random_range:
        return m, (lo, hi)
    a, b = draw(delay_ranges(lo, hi, min_width=0.05 * T))
    if m > 1 and b - (m - 1) * T <= 1e-9 * T:  # keep tau_max inside case m (tau > (m-1) T)
        b = hi
    return m, (float(a), float(b))


def delay_cases(
    T: float, max_m: int = 4, random_range: bool = True
) -> SearchStrategy[tuple[int, tuple[float, float]]]:
    """``(m, (tau_min, tau_max))``: a delay case ``m`` in ``1..max_m`` and a delay range inside it.

    Case ``m`` is ``(m-1) T < tau <= m T`` (case 1: ``0 <= tau <= T``), Fan et al.'s
    cases A (m = 1) and B (m = 2) and the longer ones a network meets when the delay
    exceeds several periods (the held input then comes from ``m - 1`` periods back, which
    exercises every register of a delay line).  With ``random_range`` the range is a random
    sub-interval of the case of width at least ``0.05 T`` (:func:`delay_ranges`), else the
    whole case.  Shrinks to ``m = 1`` and the whole case.
    """
    TT = check_finite_scalar(T, "T")
    if TT <= 0:
        raise ValueError(f"T must be > 0, got {TT}")
    if int(max_m) < 1:
        raise ValueError(f"max_m must be >= 1, got {max_m}")
    return _delay_case(TT, int(max_m), bool(random_range))


@st.composite
def _rotating_plant(
    draw: DrawFn, span: float, turns: tuple[float, float], n_states: tuple[int, int], n_inputs: tuple[int, int],
    real_part: tuple[float, float],
) -> Plant:
    n = int(draw(st.integers(*n_states)))
    p = int(draw(st.integers(*n_inputs)))
    turn = float(draw(st.one_of(st.sampled_from([turns[1], turns[0]]), st.floats(*turns))))
    omega = turn / span
    sigma = float(draw(st.one_of(st.sampled_from([0.0, real_part[0]]), st.floats(*real_part))))
    J = np.zeros((n, n))
    J[:2, :2] = [[sigma, omega], [-omega, sigma]]
    for k in range(2, n):
        J[k, k] = float(draw(st.sampled_from(STABLE_REAL_PARTS)))
    seed = int(draw(st.integers(0, 2**16)))
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    S = Q @ np.diag(rng.uniform(1.0, 2.0, n))  # cond(S) <= 2
    A = S @ J @ np.linalg.inv(S)
    B = S @ np.vstack([np.eye(2, p), rng.integers(-1, 2, (n - 2, p))])  # unit columns on the pair
    C = np.eye(n)
    return Plant(np.asarray(A, float), np.asarray(B, float), C)


def rotating_plants(
    span: float,
    turns: tuple[float, float] = (2.0, 8.0),
    min_states: int = 2,
    max_states: int = 3,
    min_inputs: int = 1,
    max_inputs: int = 2,
    real_part: tuple[float, float] = (-1.0, 0.5),
) -> SearchStrategy[Plant]:
    """Plants with a fast rotation: a pair ``sigma +- i omega`` with ``omega span`` in ``turns`` radians.

    ``span`` is the length of the interval the property integrates over (a delay range, a
    sampling period): over it the flow ``exp(A t)`` turns by several radians, the regime in
    which bounds on ``F(tau) = int exp(A s) ds``-type terms (the generic delay-uncertainty
    form) are hardest, and in which a bound that holds only for slow rotation fails.
    ``A = S J S^{-1}`` with ``J = blkdiag([[sigma, omega], [-omega, sigma]], stable reals)``,
    ``cond(S) <= 2``; ``B`` acts on the rotating pair (controllable pair), ``C = I``.
    Tries the extreme turn values first; shrinks to ``n = 2``, the largest turn, ``sigma = 0``.
    """
    sp = check_finite_scalar(span, "span")
    if sp <= 0:
        raise ValueError(f"span must be > 0, got {sp}")
    lo, hi = (check_finite_scalar(t, "turns") for t in turns)
    if not 0 < lo <= hi:
        raise ValueError(f"turns must satisfy 0 < lo <= hi, got {turns}")
    _check_sizes(min_states, max_states, "states", 2)
    _check_sizes(min_inputs, max_inputs, "inputs", 1)
    return _rotating_plant(sp, (lo, hi), (int(min_states), int(max_states)),
                           (int(min_inputs), int(max_inputs)), (float(real_part[0]), float(real_part[1])))


class TriggerParameters(NamedTuple):
    """Parameters of the dynamic event-triggering rule (Arsal et al. (2024), eqs. (16)-(17))."""

    pi: float
    beta: float
    nu: float
    h0: float


@st.composite
def _trigger_parameters(draw: DrawFn, stated_condition: bool, h0_range: tuple[float, float]) -> TriggerParameters:
    pi = float(draw(st.one_of(st.sampled_from([1.0, 0.25, 3.0]), st.floats(0.1, 4.0))))
    nu = float(draw(st.one_of(st.sampled_from([0.5, 0.1, 0.9]), st.floats(0.05, 0.95))))
    if stated_condition:  # beta > (1 - nu) pi, by construction
        beta = (1.0 - nu) * pi + float(draw(st.one_of(st.sampled_from([0.1, 1.0]), st.floats(0.01, 2.0))))
    else:
        beta = float(draw(st.one_of(st.sampled_from([0.6, 0.1, 2.0]), st.floats(0.05, 3.0))))
    lo, hi = h0_range
    simple = [x for x in (1.0, lo, hi) if lo <= x <= hi]
    h0 = float(draw(st.one_of(st.sampled_from(simple), st.floats(lo, hi))))
    return TriggerParameters(pi, beta, nu, h0)


def trigger_parameters(
    stated_condition: bool = False, h0_range: tuple[float, float] = (0.01, 5.0)
) -> SearchStrategy[TriggerParameters]:
    """``(pi, beta, nu, h0)`` for the dynamic trigger: ``pi, beta, h0 > 0``, ``0 < nu < 1``.

    ``pi`` in ``[0.1, 4]``, ``nu`` in ``[0.05, 0.95]``, ``beta`` in ``[0.05, 3]``, ``h0`` in
    ``h0_range`` (default ``[0.01, 5]``; simple values first: ``pi = 1``, ``nu = 0.5``,
    ``beta = 0.6``, ``h0 = 1``, then the ends).  A simulation property bounds the event rate
    through ``h0_range`` (the threshold is ``pi h``).  With ``stated_condition``
    ``beta > (1 - nu) pi`` holds by construction (the condition the proof of Theorem 1 needs
    in step (41)).
    """
    lo, hi = _bounds(h0_range[0], h0_range[1], "h0_min", "h0_max")
    if lo <= 0:
        raise ValueError(f"h0_range must be positive, got {h0_range}")
    return _trigger_parameters(bool(stated_condition), (lo, hi))
