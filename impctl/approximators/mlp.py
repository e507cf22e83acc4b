"""A two-layer feed-forward network trained on line by back-propagation with momentum.

Jung & Hsia section 5, eqs. (11)–(20): n_I inputs x, n_H sigmoid hidden nodes, n_O linear
outputs, biases on both layers:

    s1_j = f(Σ_i x̄_i w1_ij + b1_j),  f(z) = 1 / (1 + e^(−z))                 (11), (20)
    Φ_k  = Σ_j w2_jk s1_j + b2_k                                              (12)

trained to minimise J = ½ vᵀv (13) for a training signal v with ∂v/∂Φ = −I (14), i.e. along
+(∂Φ/∂w)ᵀ v, with a momentum term:

    Δw(t) = η (∂Φ/∂w)ᵀ v + α Δw(t − 1)                                        (15)
    Δw2_jk = η s1_j v_k + α Δw2_jk(t−1),      Δb2_k = η v_k + α Δb2_k(t−1)       (16), (19)
    Δw1_ij = η x̄_i s1_j (1 − s1_j) Σ_k w2_jk v_k + α Δw1_ij(t−1)  (and b1 with x̄_i = 1)

The text of (16)–(18) is lost in the damaged copy; the forms above are the gradient of (12)
(standard back-propagation), which is what (15) prescribes.

Additions (named): inputs are mapped by a fixed affine normalisation x̄ = (x − offset)/scale
before the first layer (the paper feeds raw positions; in metres around 0.5 m with 1 mm
differences between samples the sigmoids would all sit at the same operating point); the
output layer starts at zero (Φ = 0 before learning: the controller begins as the plain
impedance law); :meth:`freeze` stops learning (the frozen-weights baseline). Nothing here
knows about robots.
"""

from __future__ import annotations

import numpy as np

from ..exceptions import ImpctlError


class TwoLayerMLP:
    """Jung & Hsia's compensator network (eqs. (11)–(20)).

    Args:
        n_inputs, n_hidden, n_outputs: n_I, n_H, n_O.
        rng: seeded generator for the first-layer weights w1 ~ U(−weight_scale, weight_scale)
            and b1 ~ U(−weight_scale, weight_scale) (the only random draw).
        learning_rate: η (> 0); momentum: α ∈ [0, 1).
        input_offset, input_scale: the normalisation x̄ = (x − offset)/scale (scalars or (n_I,)).
        weight_scale: half-width of the uniform first-layer initialisation.
    """

    def __init__(self, n_inputs: int, n_hidden: int, n_outputs: int, rng: np.random.Generator, *,
                 learning_rate: float, momentum: float = 0.0, input_offset=0.0, input_scale=1.0,
                 weight_scale: float = 1.0):
        for name, n in (("n_inputs", n_inputs), ("n_hidden", n_hidden), ("n_outputs", n_outputs)):
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
                raise ImpctlError(f"TwoLayerMLP: {name} must be an integer >= 1, got {n!r}")
        if not (np.isfinite(learning_rate) and learning_rate > 0):
            raise ImpctlError(f"TwoLayerMLP: learning_rate η must be > 0, got {learning_rate}")
        if not (np.isfinite(momentum) and 0 <= momentum < 1):
            raise ImpctlError(f"TwoLayerMLP: momentum α must be in [0, 1), got {momentum}")
        if not (np.isfinite(weight_scale) and weight_scale > 0):
            raise ImpctlError(f"TwoLayerMLP: weight_scale must be > 0, got {weight_scale}")
        self.n_inputs, self.n_hidden, self.n_outputs = int(n_inputs), int(n_hidden), int(n_outputs)
        self.offset = self._per_input("input_offset", input_offset)
        self.inv_scale = 1.0 / self._per_input("input_scale", input_scale, positive=True)
        self.eta = float(learning_rate)
        self.alpha = float(momentum)
        self.weight_scale = float(weight_scale)
        self._rng = rng
        self.frozen = False
        self.initialise()

    def _per_input(self, name, value, positive=False) -> np.ndarray:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (self.n_inputs,)).copy()
        if not np.all(np.isfinite(arr)) or (positive and not np.all(arr > 0)):
            raise ImpctlError(f"TwoLayerMLP: {name} must be finite{' and > 0' if positive else ''}, "
                              f"got {np.asarray(value).tolist()}")
        return arr

    def initialise(self) -> None:
        """New random first layer, zero output layer, zero momentum."""
        a = self.weight_scale
        self.w1 = self._rng.uniform(-a, a, (self.n_inputs, self.n_hidden))
        self.b1 = self._rng.uniform(-a, a, self.n_hidden)
        self.w2 = np.zeros((self.n_hidden, self.n_outputs))
        self.b2 = np.zeros(self.n_outputs)
        self._dw1 = np.zeros_like(self.w1)
        self._db1 = np.zeros_like(self.b1)
        self._dw2 = np.zeros_like(self.w2)
        self._db2 = np.zeros_like(self.b2)
        self._xbar = np.zeros(self.n_inputs)
        self._s1 = np.full(self.n_hidden, 0.5)

    def forward(self, x: np.ndarray) -> np.ndarray:
        """Φ(x), shape (n_O,) (eqs. (11), (12)); remembers x̄ and s1 for :meth:`update`."""
        xbar = (x - self.offset) * self.inv_scale
        z = xbar @ self.w1 + self.b1
        s1 = 0.5 * (1.0 + np.tanh(0.5 * z))   # f(z) = 1/(1 + e^(−z)) without overflow
        self._xbar, self._s1 = xbar, s1
        return s1 @ self.w2 + self.b2

    def update(self, v: np.ndarray) -> None:
        """One step of (15) with the training signal v (n_O,) at the last :meth:`forward` input."""
        if self.frozen:
            return
        eta, alpha, s1 = self.eta, self.alpha, self._s1
        back = (self.w2 @ v) * s1 * (1.0 - s1)           # ∂J/∂z of the hidden layer (before w2 moves)
        dw2 = self._dw2
        dw2 *= alpha
        dw2 += (eta * s1)[:, None] * v
        db2 = self._db2
        db2 *= alpha
        db2 += eta * v
        dw1 = self._dw1
        dw1 *= alpha
        dw1 += (eta * self._xbar)[:, None] * back
        db1 = self._db1
        db1 *= alpha
        db1 += eta * back
        self.w2 += dw2
        self.b2 += db2
        self.w1 += dw1
        self.b1 += db1

    def freeze(self) -> None:
        """Stop learning (the weights stay as they are)."""
        self.frozen = True

    def unfreeze(self) -> None:
        self.frozen = False

    def parameters(self) -> np.ndarray:
        """All weights and biases as one vector [w1, b1, w2, b2] (flattened)."""
        return np.concatenate([self.w1.ravel(), self.b1, self.w2.ravel(), self.b2])

    def weight_norm(self) -> float:
        """Euclidean norm of :meth:`parameters` (NaN/inf when the weights have diverged)."""
        w1, w2 = self.w1.ravel(), self.w2.ravel()
        return float(np.sqrt(w1.dot(w1) + self.b1.dot(self.b1) + w2.dot(w2) + self.b2.dot(self.b2)))

    def state(self) -> dict:
        """A copy of the weights (to restore with :meth:`load_state`)."""
        return {k: getattr(self, k).copy() for k in ("w1", "b1", "w2", "b2")}

    def load_state(self, state: dict) -> None:
        for k in ("w1", "b1", "w2", "b2"):
            arr = np.asarray(state[k], dtype=float)
            if arr.shape != getattr(self, k).shape:
                raise ImpctlError(f"TwoLayerMLP.load_state: {k} has shape {arr.shape}, "
                                  f"expected {getattr(self, k).shape}")
            setattr(self, k, arr.copy())
        for d in (self._dw1, self._db1, self._dw2, self._db2):
            d[:] = 0.0
