"""Gaussian RBF networks organised as GL matrices (Li/Ge eqs. (2)–(5), (16), Remark 1).

One network per matrix entry (Li/Ge eq. (2)):

    m_ij(q) ≈ θ_ijᵀ ξ_ij(q),   ξ_ijl(x) = exp(−(x − μ_l)ᵀ(x − μ_l) / σ²),  l = 1..p     (3)

A GL ("General-Leeway / Ge-Lee") matrix {A} collects column vectors a_ij of possibly
different sizes per entry; the operations of Remark 1 / eq. (4) are

    {A}ᵀ • {B} = [a_ijᵀ b_ij]   (a matrix of scalars)      → :func:`gl_dot`
    {A} • C    = [c_ij a_ij]    (scale each entry's vector) → :func:`gl_scale`

and the estimate of eq. (16) is M̂(q) = {Θ̂_M}ᵀ • {Ξ_M(q)}.

Storage: a GL matrix of shape ``shape`` (``(r, c)`` for M, C; ``(r,)`` for G) whose entries
have p_ij ≤ p_max nodes is stored as a dense array ``shape + (p_max,)`` with the unused
slots of short entries held at zero by a mask (so the vectorised products are exact GL
products). When every entry shares one basis (the paper's section 4: the same ten
centres for all entries) :meth:`GLMatrixRBF.activations_shared` returns the single
(p,) activation vector and ``θ @ ξ`` evaluates the whole matrix.

Units: the input x is whatever the caller feeds (rad for q, rad and rad/s for η = [q; q̇]);
σ² has the squared input unit; activations are dimensionless; weights carry the unit of
the approximated entry (kg·m², N·m·s, N·m).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..exceptions import ImpctlError

__all__ = ["GaussianRBF", "GLMatrixRBF", "gl_dot", "gl_scale"]


class GaussianRBF:
    """A layer of p Gaussian radial basis functions on ℝᵈ.  # Li/Ge eq. (3)

    ξ_l(x) = exp(−‖x − μ_l‖² / σ_l²)

    Args:
        centres: μ, shape (p, d).
        sigma2: σ² > 0, a scalar or one value per node, shape (p,) (squared input unit).
    """

    def __init__(self, centres, sigma2):
        mu = np.asarray(centres, dtype=float)
        if mu.ndim != 2 or mu.shape[0] < 1 or mu.shape[1] < 1 or not np.all(np.isfinite(mu)):
            raise ImpctlError(
                f"GaussianRBF: expected finite centres of shape (p, d) with p, d >= 1, got {mu.shape}"
            )
        s2 = np.broadcast_to(np.asarray(sigma2, dtype=float), (mu.shape[0],)).copy()
        if not np.all(s2 > 0) or not np.all(np.isfinite(s2)):
            raise ImpctlError(
                f"GaussianRBF: sigma2 must be finite and > 0, got {np.asarray(sigma2).tolist()}"
            )
        self.centres = mu
        self.sigma2 = s2
        self._inv = 1.0 / s2
        self.p, self.input_dim = mu.shape

    @classmethod
    def constant(cls, p: int, input_dim: int, value: float, sigma2: float) -> GaussianRBF:
        """All p centres at the same point (value, …, value): Li/Ge section 4 (μ = 0.1, σ² = 1)."""
        if p < 1 or input_dim < 1:
            raise ImpctlError(
                f"GaussianRBF.constant: need p >= 1 and input_dim >= 1, got p={p}, d={input_dim}"
            )
        return cls(np.full((p, input_dim), float(value)), sigma2)

    @classmethod
    def along_path(cls, points, p: int, width: float = 1.0, min_sigma2: float = 1e-6) -> GaussianRBF:
        """p centres spread evenly by arc length along a sampled path ``points`` (N, d).

        σ² = (width · Δs)² with Δs the arc-length spacing of the centres (so neighbouring
        Gaussians overlap at exp(−1/width²)); floored at ``min_sigma2`` for a nearly
        stationary path. Used to put the centres where the arm actually moves.
        """
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[0] < 2:
            raise ImpctlError(
                f"GaussianRBF.along_path: expected points of shape (N >= 2, d), got {pts.shape}"
            )
        if p < 1 or not width > 0:
            raise ImpctlError(f"GaussianRBF.along_path: need p >= 1 and width > 0, got p={p}, width={width}")
        seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        total = s[-1]
        if p == 1 or total <= 0.0:
            targets = np.full(p, 0.5 * total)
        else:
            targets = np.linspace(0.0, total, p)
        centres = np.stack([np.interp(targets, s, pts[:, j]) for j in range(pts.shape[1])], axis=1)
        spacing = total / max(p - 1, 1)
        sigma2 = max((width * spacing) ** 2, float(min_sigma2))
        return cls(centres, sigma2)

    def __call__(self, x) -> np.ndarray:
        """ξ(x), shape (p,), for x of shape (d,)."""
        diff = self.centres - x
        return np.exp(-np.einsum("ij,ij->i", diff, diff) * self._inv)

    def many(self, X) -> np.ndarray:
        """ξ for each row of X (N, d) → (N, p)."""
        X = np.asarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.input_dim:
            raise ImpctlError(
                f"GaussianRBF.many: expected inputs of shape (N, {self.input_dim}), got {X.shape}"
            )
        d2 = np.sum((X[:, None, :] - self.centres[None, :, :]) ** 2, axis=2)
        return np.exp(-d2 * self._inv[None, :])


def gl_dot(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """{A}ᵀ • {B} = [a_ijᵀ b_ij]   (Li/Ge eq. (4)); A, B of shape shape + (p,) → shape."""
    A = np.asarray(A)
    B = np.asarray(B)
    if A.shape != B.shape:
        raise ImpctlError(f"gl_dot: GL matrices must have the same stored shape, got {A.shape} and {B.shape}")
    return np.sum(A * B, axis=-1)


def gl_scale(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """{A} • C = [c_ij a_ij]   (Li/Ge eq. (4)); A of shape shape + (p,), C of shape ``shape``."""
    A = np.asarray(A)
    C = np.asarray(C)
    if A.shape[:-1] != C.shape:
        raise ImpctlError(
            f"gl_scale: scalar matrix must have shape {A.shape[:-1]} (the GL matrix's), got {C.shape}"
        )
    return A * C[..., None]


class GLMatrixRBF:
    """A GL matrix of Gaussian RBF networks: one network per entry.  # Li/Ge eqs. (5), (16)

    Args:
        shape: ``(r, c)`` for a matrix (M, C) or ``(r,)`` for a vector (G).
        bases: one :class:`GaussianRBF` shared by all entries, or a nested sequence of
            that shape with one basis per entry (entries may have different node counts
            p_ij: the leeway of GL matrices). All bases take inputs of the same size d.

    The estimate of an entry is θ_ijᵀ ξ_ij(x); :meth:`evaluate` returns the whole matrix
    {Θ}ᵀ • {Ξ(x)}. Weights are arrays of shape ``shape + (p_max,)``; slots beyond p_ij
    are masked (their activation is always 0, their weight never changes under the
    learning laws, which are all of the form Δθ_ij ∝ ξ_ij).
    """

    def __init__(self, shape: Sequence[int], bases):
        shape = tuple(int(s) for s in shape)
        if len(shape) not in (1, 2) or any(s < 1 for s in shape):
            raise ImpctlError(f"GLMatrixRBF: shape must be (r,) or (r, c) with positive sizes, got {shape}")
        self.shape = shape
        self.shared: GaussianRBF | None
        if isinstance(bases, GaussianRBF):
            self.shared = bases
            grid = np.empty(shape, dtype=object)
            for idx in np.ndindex(shape):
                grid[idx] = bases
        else:
            self.shared = None
            grid = np.empty(shape, dtype=object)
            try:
                for idx in np.ndindex(shape):
                    item = bases
                    for i in idx:
                        item = item[i]
                    grid[idx] = item
            except (IndexError, TypeError, KeyError) as exc:
                raise ImpctlError(
                    f"GLMatrixRBF: bases must be one GaussianRBF or a nested sequence of shape {shape}: {exc}"
                ) from None
            for idx in np.ndindex(shape):
                if not isinstance(grid[idx], GaussianRBF):
                    raise ImpctlError(
                        f"GLMatrixRBF: entry {idx} is {type(grid[idx]).__name__}, expected GaussianRBF"
                    )
        dims = {grid[idx].input_dim for idx in np.ndindex(shape)}
        if len(dims) != 1:
            raise ImpctlError(
                f"GLMatrixRBF: all entries must take the same input size, got sizes {sorted(dims)}"
            )
        self.input_dim = dims.pop()
        self.bases = grid
        self.node_counts = np.array([grid[idx].p for idx in np.ndindex(shape)], dtype=int).reshape(shape)
        self.p_max = int(self.node_counts.max())
        mask = np.zeros(shape + (self.p_max,))
        for idx in np.ndindex(shape):
            mask[idx + (slice(0, self.node_counts[idx]),)] = 1.0
        self.mask = mask

    @property
    def weight_shape(self) -> tuple[int, ...]:
        return self.shape + (self.p_max,)

    def zeros(self) -> np.ndarray:
        """Zero weights Θ, shape ``shape + (p_max,)``."""
        return np.zeros(self.weight_shape)

    def activations_shared(self, x) -> np.ndarray:
        """ξ(x), shape (p,), when all entries share one basis (the fast path)."""
        if self.shared is None:
            raise ImpctlError(
                "GLMatrixRBF.activations_shared: the entries have different bases; use activations()"
            )
        return self.shared(x)

    def activations(self, x) -> np.ndarray:
        """{Ξ(x)}: the activation vector of every entry, shape ``shape + (p_max,)``."""
        if self.shared is not None:
            return np.broadcast_to(self.shared(x), self.weight_shape).copy()
        out = np.zeros(self.weight_shape)
        cache: dict[int, np.ndarray] = {}
        for idx in np.ndindex(self.shape):
            basis = self.bases[idx]
            key = id(basis)
            if key not in cache:
                cache[key] = basis(x)
            out[idx + (slice(0, basis.p),)] = cache[key]
        return out

    def evaluate(self, theta: np.ndarray, x) -> np.ndarray:
        """{Θ}ᵀ • {Ξ(x)}, shape ``shape`` (Li/Ge eq. (16))."""
        theta = np.asarray(theta, dtype=float)
        if theta.shape != self.weight_shape:
            raise ImpctlError(
                f"GLMatrixRBF.evaluate: expected weights of shape {self.weight_shape}, got {theta.shape}"
            )
        if self.shared is not None:
            return theta @ self.shared(x)
        return gl_dot(theta, self.activations(x))
