"""Matrix terms of lumped mechanical elements, shared by the component modules.

The component modules (motor, gears, screw_fork) add their own inertias, springs and
dampers to the assembly's mechanical matrices ``M, C, K`` with these helpers.
"""

from __future__ import annotations

import numpy as np


def add_torsion(mat: np.ndarray, a: int, b: int, k: float) -> None:
    """Add an element of stiffness (or damping) ``k`` between DOFs ``a`` and ``b`` to ``mat``.

    The element's torque on ``a`` is ``-k (q_a - q_b)``, on ``b`` the opposite.
    """
    mat[a, a] += k
    mat[b, b] += k
    mat[a, b] -= k
    mat[b, a] -= k
