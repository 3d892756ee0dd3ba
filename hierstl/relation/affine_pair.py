"""The error dynamics of an affine triple (Σ, Σ′, u_v) in ``ξ = (x, z)`` (Eqs. (1), (3), (4)).

With Σ and Σ′ given by :class:`~hierstl.sets.affine.AffineDynamics` and an
:class:`~hierstl.interface.AffineInterface`, all quantities of Definitions 3.1–3.3 are affine in
``(ξ, v, w, p)``, ``p`` standing for ``p(x)`` in its bound:

* the ε-set of Def. 3.1/3.3 is the cylinder ``{ξ : ‖C x − H z‖ ≤ ε}`` — it constrains only the
  *output* error; directions of ``x − P z`` in which it is unbounded are reported;
* the input ``u = R v + [−K, Q + K P] ξ``, the next output error
  ``C x⁺ − H z⁺ = L ξ + N v + C E w + C p + c₀`` and the next ``x⁺ − P z⁺`` are linear images.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hierstl.interface import AffineInterface
from hierstl.sets.affine import AffineDynamics

from .functions import NormSimulationFunction
from .reports import format_value

__all__ = [
    "AffinePair",
    "affine_pair",
]


@dataclass(frozen=True, eq=False)
class AffinePair:
    """Matrices of the error dynamics in ``ξ = (x, z)`` (see module docstring).

    Parameters
    ----------
    con : AffineDynamics
        Σ (``x⁺ = A x + B u + E w + c + p(x)``, ``y = C x``).
    abs_ : AffineDynamics
        Σ′ (``z⁺ = F z + G v + c′``, ``q = H z``).
    itf : AffineInterface
        ``u = R v + Q z − K (x − P z)``.
    """

    con: AffineDynamics
    abs_: AffineDynamics
    itf: AffineInterface

    @property
    def nx(self) -> int:
        return self.con.n_x

    @property
    def nz(self) -> int:
        return self.abs_.n_x

    def out_err(self) -> np.ndarray:
        """``O = [C, −H]``: output error ``O ξ``.

        Returns
        -------
        numpy.ndarray
        """
        return np.hstack([self.con.C, -self.abs_.C])

    def input_map(self) -> np.ndarray:
        """``L = [−K, Q + K P]`` with ``u = R v + L ξ``.

        Returns
        -------
        numpy.ndarray
        """
        return self.itf.stacked()[1]

    def next_state_maps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``x⁺ = X ξ + BR v + E w + c + p``, ``z⁺ = Z ξ + G v + c′``: returns ``X, Z, BR``.

        Returns
        -------
        X, Z, BR : numpy.ndarray
        """
        A, B = self.con.A, self.con.B
        L = self.input_map()
        X = np.hstack([A, np.zeros((self.nx, self.nz))]) + B @ L
        Z = np.hstack([np.zeros((self.nz, self.nx)), self.abs_.A])
        return X, Z, B @ self.itf.R

    def next_output_error(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``L, N, CE, c₀`` with ``C x⁺ − H z⁺ = L ξ + N v + CE w + C p + c₀``.

        Returns
        -------
        L, N, CE, c0 : numpy.ndarray
        """
        C, H = self.con.C, self.abs_.C
        X, Z, BR = self.next_state_maps()
        return (C @ X - H @ Z, C @ BR - H @ self.abs_.B, C @ self.con.E,
                C @ self.con.c - H @ self.abs_.c)

    def next_v_coords(self, V: NormSimulationFunction):
        """``S(x⁺ − P_V z⁺) = S(Lv ξ + Nv v + E w + cv + p)``; returns ``Lv, Nv, cv``.

        Parameters
        ----------
        V : NormSimulationFunction
            Supplies ``P``.

        Returns
        -------
        Lv, Nv, cv : numpy.ndarray
        """
        X, Z, BR = self.next_state_maps()
        P = V.P
        return X - P @ Z, BR - P @ self.abs_.B, self.con.c - P @ self.abs_.c

    def split(self, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``ξ ↦ (x, z)``.

        Parameters
        ----------
        xi : numpy.ndarray
            ``(n_x + n_z,)``.

        Returns
        -------
        x, z : numpy.ndarray
        """
        return xi[: self.nx], xi[self.nx:]

    def p_bound(self) -> Any:
        """The set bounding ``p(x)`` (None without a nonlinearity).

        Returns
        -------
        Polytope, Ball or None
        """
        return self.con.nonlinearity_bound


def affine_pair(concrete, abstract, interface) -> AffinePair | None:
    """The :class:`AffinePair` of a triple, or None when some part is not affine.

    Parameters
    ----------
    concrete, abstract : ConcreteSystem, AbstractSystem
        Σ and Σ′ (affine when built ``from_affine``).
    interface : Interface
        u_v (affine when an :class:`~hierstl.interface.AffineInterface`).

    Returns
    -------
    AffinePair or None
    """
    if (
        concrete.affine is not None
        and abstract.affine is not None
        and isinstance(interface, AffineInterface)
    ):
        return AffinePair(concrete.affine, abstract.affine, interface)
    return None


def unconstrained_note(pair: AffinePair) -> str | None:
    """Directions of ``x − P z`` left free by the ε-set ``‖C x − H z‖ ≤ ε`` (None if none).

    Parameters
    ----------
    pair : AffinePair
        The triple.

    Returns
    -------
    str or None
    """
    O = pair.out_err()
    null = np.eye(O.shape[1]) - np.linalg.pinv(O) @ O
    T = np.hstack([np.eye(pair.nx), -pair.itf.P])
    img = T @ null
    if np.linalg.norm(img) <= 1e-10:
        return None
    u, s, _ = np.linalg.svd(img)
    r = int(np.sum(s > 1e-10 * max(1.0, s[0])))
    dirs = "; ".join(format_value(u[:, i]) for i in range(r))
    return (
        f"the ε-set ‖h(x) − κ(z)‖ ≤ ε constrains only the output error: x − Pz is unconstrained "
        f"in {r} direction(s) {dirs}"
    )
