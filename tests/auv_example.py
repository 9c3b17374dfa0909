"""The six-AUV example of Arsal et al. (2024), Sec. 4, shared by the triggering and simulator tests.

Test data only (library code holds no paper numbers): the printed A, B = H, C, gains K and
L_ob (x-y couplings dropped), mu, the drag coefficient, the candidate graph G* of the
reconstruction notes (a guess; see reproductions/arsal2024), and the notes' P guess.
"""

from __future__ import annotations

import numpy as np

I3 = np.eye(3)
Z3 = np.zeros((3, 3))
A_AUV = np.block([[Z3, I3], [Z3, Z3]])
B_AUV = np.vstack([Z3, I3])
H_AUV = B_AUV
C_AUV = np.hstack([I3, Z3])
K_AUV = np.hstack([0.21 * I3, 0.491 * I3])
LOB_AUV = np.vstack([0.9631 * I3, 1.3280 * I3])
MU_AUV = 0.0869
K_DRAG = 0.15
A_STAR = np.array(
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
# The notes' P guess: K / mu = B^T P fixes the lower block row; P11 = 2 P21^T P22^-1 P21.
P21 = (0.21 / MU_AUV) * I3
P22 = (0.491 / MU_AUV) * I3
P_AUV = np.block([[2 * P21.T @ np.linalg.inv(P22) @ P21, P21.T], [P21, P22]])
