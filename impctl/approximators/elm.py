"""Extreme learning machines: batch ELM and the online sequential ELM (OS-ELM).

A single-hidden-layer network with random, fixed input weights and biases and a sigmoid
hidden layer; only the output weights are learned, by linear least squares
(Duan et al. eqs. (5)–(9), after Huang et al.'s ELM and Liang et al.'s OS-ELM [39]):

    o = f(x) = Σ_i β_i g(w_iᵀ x̄ + b_i),   x̄ = (x − x_offset) / x_scale          (5)
    O = H βᵀ,  H[n, i] = g(w_iᵀ x̄_n + b_i)                                            (6)
    βᵀ = H† O = (HᵀH)⁻¹ HᵀO   (rank H = Ñ)                                             (8), (9)

OS-ELM (Duan eqs. (10)–(11)): initialise on a first chunk of N0 ≥ Ñ samples,
δ0 = (H0ᵀH0)⁻¹, β0ᵀ = δ0 H0ᵀ O0, then for every further chunk (H, O):

    δ ← δ − δ Hᵀ (I + H δ Hᵀ)⁻¹ H δ
    βᵀ ← βᵀ + δ Hᵀ (O − H βᵀ)                                                          (11)

which is the recursive form of (9) on all data seen so far.

Shapes: inputs X (N, d_in), targets O (N, d_out), hidden H (N, Ñ); ``beta`` stores the
paper's βᵀ, shape (Ñ, d_out). The paper's W (d × Ñ) is ``input_weights``.

Additions (named): an optional ridge term λ (δ0 = (H0ᵀH0 + λI)⁻¹, the regularised
OS-ELM): with λ > 0 the recursion equals the batch ridge solution (HᵀH + λI)⁻¹HᵀO on all
data; λ = 0 is the paper's formulation. Inputs are mapped by a fixed affine normalisation
(x − x_offset)/x_scale before the random layer, so weights drawn in [−a, a] suit data in
metres or millimetres alike; the paper feeds raw positions (offset 0, scale 1).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_triangular

from ..exceptions import ImpctlError


def sigmoid(z: np.ndarray) -> np.ndarray:
    """g(z) = 1 / (1 + e^(−z)), evaluated as ½(1 + tanh(z/2)) (no overflow)."""
    return 0.5 * (1.0 + np.tanh(0.5 * z))


def _as_2d(name: str, X, n_cols: int) -> np.ndarray:
    arr = np.asarray(X, dtype=float)
    if arr.ndim == 1 and n_cols == arr.shape[0]:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n_cols:
        raise ImpctlError(f"{name}: expected shape (N, {n_cols}), got {np.shape(X)}")
    if not np.all(np.isfinite(arr)):
        raise ImpctlError(f"{name}: values must be finite")
    return arr


class ELM:
    """Batch extreme learning machine with a sigmoid hidden layer (Duan eqs. (5)–(9)).

    Args:
        n_inputs, n_outputs: d_in, d_out.
        n_hidden: Ñ, number of hidden nodes.
        rng: the seeded generator that draws W ~ U(−weight_scale, weight_scale)^(d_in×Ñ) and
            b ~ U(−bias_scale, bias_scale)^Ñ (nothing else is random).
        input_offset, input_scale: the fixed normalisation x̄ = (x − offset)/scale (same units
            as x; scale a scalar or (d_in,)).
    """

    def __init__(self, n_inputs: int, n_outputs: int, n_hidden: int, rng: np.random.Generator, *,
                 weight_scale: float = 1.0, bias_scale: float = 1.0, input_offset=None, input_scale=1.0):
        if n_inputs < 1 or n_outputs < 1 or n_hidden < 1:
            raise ImpctlError(f"ELM sizes must be >= 1, got n_inputs={n_inputs}, n_outputs={n_outputs}, "
                              f"n_hidden={n_hidden}")
        if not isinstance(rng, np.random.Generator):
            raise ImpctlError(f"ELM needs a seeded numpy Generator, got {type(rng).__name__}")
        if not weight_scale > 0 or not bias_scale >= 0:
            raise ImpctlError(f"ELM weight_scale must be > 0 and bias_scale >= 0, got {weight_scale}, {bias_scale}")
        self.n_inputs, self.n_outputs, self.n_hidden = int(n_inputs), int(n_outputs), int(n_hidden)
        self.input_weights = rng.uniform(-weight_scale, weight_scale, (self.n_inputs, self.n_hidden))
        self.biases = rng.uniform(-bias_scale, bias_scale, self.n_hidden)
        offset = np.zeros(self.n_inputs) if input_offset is None else np.asarray(input_offset, dtype=float)
        scale = np.broadcast_to(np.asarray(input_scale, dtype=float), (self.n_inputs,)).copy()
        if offset.shape != (self.n_inputs,):
            raise ImpctlError(f"ELM input_offset: expected shape ({self.n_inputs},), got {offset.shape}")
        if not np.all(scale > 0):
            raise ImpctlError(f"ELM input_scale must be > 0, got {scale.tolist()}")
        self.input_offset, self.input_scale = offset, scale
        # fold the normalisation into the first layer: z = x W' + b'
        self._W = self.input_weights / scale[:, None]
        self._b = self.biases - offset @ self._W
        self.beta = np.zeros((self.n_hidden, self.n_outputs))

    def hidden(self, X) -> np.ndarray:
        """Hidden-layer output H (N, Ñ) of inputs X (N, d_in) (eq. (6)'s H(W, b))."""
        X = _as_2d("ELM input", X, self.n_inputs)
        return sigmoid(X @ self._W + self._b)

    def predict(self, X) -> np.ndarray:
        """Network output H βᵀ: (N, d_out) for X (N, d_in), (d_out,) for a single x (d_in,)."""
        return sigmoid(np.asarray(X, dtype=float) @ self._W + self._b) @ self.beta

    def jacobian(self, x) -> np.ndarray:
        """∂f/∂x (d_out, d_in) at a single input x: βᵀ diag(g'(z)) W'ᵀ, g' = g(1 − g)."""
        h = sigmoid(np.asarray(x, dtype=float) @ self._W + self._b)
        return (self.beta.T * (h * (1.0 - h))) @ self._W.T

    def fit(self, X, O, ridge: float = 0.0) -> ELM:
        """Batch output weights on all data: βᵀ = H†O (eq. (7), ridge = 0, minimum-norm least squares)
        or (HᵀH + λI)⁻¹HᵀO (ridge λ > 0)."""
        H = self.hidden(X)
        O = _as_2d("ELM targets", O, self.n_outputs)
        if H.shape[0] != O.shape[0]:
            raise ImpctlError(f"ELM fit: {H.shape[0]} inputs but {O.shape[0]} targets")
        if ridge < 0:
            raise ImpctlError(f"ELM ridge must be >= 0, got {ridge}")
        if ridge == 0.0:
            self.beta = np.linalg.lstsq(H, O, rcond=None)[0]
        else:
            A = H.T @ H + ridge * np.eye(self.n_hidden)
            self.beta = np.linalg.solve(A, H.T @ O)
        return self


class OSELM(ELM):
    """Online sequential ELM (Duan eqs. (10)–(11)); same constructor as :class:`ELM` plus ``ridge``.

    Feed data with :meth:`partial_fit` chunk by chunk: chunks are buffered until at least Ñ
    samples have arrived (the initialisation set D0, N0 ≥ Ñ), then every chunk is one
    recursive update (11). :meth:`initialize` and :meth:`update` are the two steps themselves.

    ``recursion``: ``"covariance"`` is eq. (11) as printed (the inverse δ = φ⁻¹ updated by
    the matrix-inversion lemma); its round-off grows with cond(HᵀH), so with the paper's 150
    nodes and no ridge it drifts from the batch solution (1.7e-5 relative, measured).
    ``"qr"`` (an addition, not in the paper) is the square-root information form of the same
    recursive least squares: it keeps the triangular factor R (RᵀR = φ) and z = QᵀO and
    re-triangularises [R; H_{q+1}] per chunk, so the estimate after every chunk is the batch
    least-squares solution of all data so far, to round-off of order cond(H)·ε.
    """

    def __init__(self, n_inputs: int, n_outputs: int, n_hidden: int, rng: np.random.Generator, *,
                 weight_scale: float = 1.0, bias_scale: float = 1.0, input_offset=None, input_scale=1.0,
                 ridge: float = 0.0, recursion: str = "covariance"):
        super().__init__(n_inputs, n_outputs, n_hidden, rng, weight_scale=weight_scale, bias_scale=bias_scale,
                         input_offset=input_offset, input_scale=input_scale)
        if ridge < 0:
            raise ImpctlError(f"OS-ELM ridge must be >= 0, got {ridge}")
        if recursion not in ("covariance", "qr"):
            raise ImpctlError(f"OS-ELM recursion must be 'covariance' (eq. (11)) or 'qr', got {recursion!r}")
        self.recursion = recursion
        self._R: np.ndarray | None = None  # "qr": upper-triangular factor of φ
        self._z: np.ndarray | None = None  # "qr": Qᵀ O (Ñ, m)
        self.ridge = float(ridge)
        self.delta: np.ndarray | None = None  # δ_q = φ_q⁻¹ (Ñ, Ñ)
        self.phi: np.ndarray | None = None    # φ_q = Σ HᵀH + λI (Ñ, Ñ), kept for constrained re-solves
        self.n_seen = 0
        self.n_chunks = 0
        self._pending_X: list[np.ndarray] = []
        self._pending_O: list[np.ndarray] = []

    @property
    def initialized(self) -> bool:
        return self.n_chunks > 0

    def initialize(self, X0, O0) -> OSELM:
        """Step 1: H0, δ0 = (H0ᵀH0 + λI)⁻¹, β0ᵀ = δ0 H0ᵀ O0 (needs N0 ≥ Ñ; rank H0 = Ñ when λ = 0)."""
        H0 = self.hidden(X0)
        O0 = _as_2d("OS-ELM targets", O0, self.n_outputs)
        if H0.shape[0] != O0.shape[0]:
            raise ImpctlError(f"OS-ELM initialisation: {H0.shape[0]} inputs but {O0.shape[0]} targets")
        if H0.shape[0] < self.n_hidden:
            raise ImpctlError(f"OS-ELM initialisation needs N0 >= Ñ = {self.n_hidden} samples (Duan step 1), "
                              f"got {H0.shape[0]}")
        phi = H0.T @ H0
        if self.ridge > 0:
            phi += self.ridge * np.eye(self.n_hidden)
        else:
            rank = np.linalg.matrix_rank(H0)
            if rank < self.n_hidden:
                raise ImpctlError(
                    f"OS-ELM initialisation needs rank(H0) = Ñ = {self.n_hidden} (Duan eq. (8)), got rank {rank}; "
                    "give more varied initial samples, fewer hidden nodes, or ridge > 0")
        try:
            chol = np.linalg.cholesky(phi)
        except np.linalg.LinAlgError as exc:
            raise ImpctlError("OS-ELM initialisation: H0ᵀH0 (+ λI) is not positive definite; "
                              "use ridge > 0") from exc
        inv_chol = np.linalg.solve(chol, np.eye(self.n_hidden))
        self.delta = inv_chol.T @ inv_chol
        self.phi = phi
        self.beta = self.delta @ (H0.T @ O0)
        if self.recursion == "qr":
            # factor [H0; √λ I] directly (never forms H0ᵀH0): R β0 = z0
            A = np.vstack([H0, np.sqrt(self.ridge) * np.eye(self.n_hidden)]) if self.ridge > 0 else H0
            B = np.vstack([O0, np.zeros((self.n_hidden, self.n_outputs))]) if self.ridge > 0 else O0
            Q, self._R = np.linalg.qr(A)
            self._z = Q.T @ B
            self.beta = solve_triangular(self._R, self._z)
            self.delta = None  # the QR form does not track δ = φ⁻¹
        self.n_seen = H0.shape[0]
        self.n_chunks = 1
        return self

    def update(self, X, O) -> OSELM:
        """Step 2 (eq. (11)) for one chunk (H_{q+1}, O_{q+1})."""
        if not self.initialized:
            raise ImpctlError("OS-ELM update before initialisation: call initialize() (or partial_fit())")
        H = self.hidden(X)
        O = _as_2d("OS-ELM targets", O, self.n_outputs)
        if H.shape[0] != O.shape[0]:
            raise ImpctlError(f"OS-ELM update: {H.shape[0]} inputs but {O.shape[0]} targets")
        if H.shape[0] == 0:
            return self
        if self.recursion == "qr":
            assert self._R is not None and self._z is not None  # set by the initial batch
            Q, self._R = np.linalg.qr(np.vstack([self._R, H]))
            self._z = Q.T @ np.vstack([self._z, O])
            self.beta = solve_triangular(self._R, self._z)
            self.phi = self.phi + H.T @ H
            self.n_seen += H.shape[0]
            self.n_chunks += 1
            return self
        delta = self.delta
        DHt = delta @ H.T                                   # δ Hᵀ (Ñ, c)
        S = np.eye(H.shape[0]) + H @ DHt                    # I + H δ Hᵀ (c, c), SPD
        gain = np.linalg.solve(S, DHt.T).T                  # δ Hᵀ S⁻¹
        delta = delta - gain @ DHt.T                        # δ − δHᵀ S⁻¹ H δ
        self.delta = 0.5 * (delta + delta.T)                # keep δ symmetric against round-off
        self.beta = self.beta + self.delta @ (H.T @ (O - H @ self.beta))
        self.phi = self.phi + H.T @ H
        self.n_seen += H.shape[0]
        self.n_chunks += 1
        return self

    def partial_fit(self, X, O) -> OSELM:
        """Feed one chunk: buffered until N0 ≥ Ñ samples are there (then :meth:`initialize`), else eq. (11)."""
        X = _as_2d("OS-ELM input", X, self.n_inputs)
        O = _as_2d("OS-ELM targets", O, self.n_outputs)
        if X.shape[0] != O.shape[0]:
            raise ImpctlError(f"OS-ELM chunk: {X.shape[0]} inputs but {O.shape[0]} targets")
        if self.initialized:
            return self.update(X, O)
        self._pending_X.append(X)
        self._pending_O.append(O)
        if sum(len(x) for x in self._pending_X) >= self.n_hidden:
            X0, O0 = np.vstack(self._pending_X), np.vstack(self._pending_O)
            self._pending_X, self._pending_O = [], []
            self.initialize(X0, O0)
        return self

    @property
    def n_pending(self) -> int:
        """Samples buffered before initialisation (not yet in β)."""
        return sum(len(x) for x in self._pending_X)
