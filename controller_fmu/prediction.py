"""The linear model the MPC works on, and its output prediction (paper section II).

Feedback linearization (21) turns the arm into two double integrators (22)
in z = Ts(x) = [q1, q2, q1dot, q2dot] (19)-(20). With a zero-order hold at
Ts the discretization (4) is exact:

    Ad = [[I, Ts I], [0, I]],   Bd = [[Ts^2/2 I], [Ts I]],   C = [I 0].

Over the cost horizon j = N1..N2 the outputs are Y = f + H V, with
V = [v(k); ...; v(k+Nu-1)] the Nu moves and f = F z(k) the free response.
Two tails fix what v does after the Nu moves (TAILS):

- "zero": the paper's printed H, blocks h(j,i) = C Ad^(j-i) Bd: v = 0 after
  the Nu moves, so each move acts for one sample and the arm then coasts.
- "hold": the last move is held up to N2 (v(k+j) = v(k+Nu-1) for j >= Nu),
  the "input remains constant" of the text; the last column of H then sums
  the blocks h(j,i) for i >= Nu.

In both, f = C Ad^j z(k) is the response to v = 0 (the cost (5) weighs v,
not its increments, so V is the absolute input).
"""
from __future__ import annotations

import numpy as np

TAILS = ("zero", "hold")


def discrete_double_integrator(Ts: float):
    """(Ad, Bd, C) of eq. (4) for the linearized arm (22), zero-order hold at Ts."""
    I, O = np.eye(2), np.zeros((2, 2))
    Ad = np.block([[I, Ts * I], [O, I]])
    Bd = np.vstack([0.5 * Ts * Ts * I, Ts * I])
    C = np.hstack([I, O])
    return Ad, Bd, C


def prediction_matrices(Ts: float, N1: int, N2: int, Nu: int, tail: str):
    """(F, H) of eq. (6): the stacked outputs y(k+N1..k+N2) are F z(k) + H V.

    Rows are [y1(k+N1), y2(k+N1), y1(k+N1+1), ...]; columns of H are
    [v1(k), v2(k), v1(k+1), ...].
    """
    if tail not in TAILS:
        raise ValueError(f"tail {tail!r}: must be one of {', '.join(TAILS)}")
    Ad, Bd, C = discrete_double_integrator(Ts)
    powers = [np.linalg.matrix_power(Ad, n) for n in range(N2 + 1)]

    def h(j, i):  # the impulse-response block of move i (v(k+i-1)) on y(k+j)
        return C @ powers[j - i] @ Bd if j >= i else np.zeros((2, 2))

    def block(j, i):
        if tail == "hold" and i == Nu:  # the last move acts at k+Nu-1, ..., k+j-1
            return sum((h(j, n) for n in range(Nu, j + 1)), np.zeros((2, 2)))
        return h(j, i)

    horizon = range(N1, N2 + 1)
    F = np.vstack([C @ powers[j] for j in horizon])
    H = np.block([[block(j, i) for i in range(1, Nu + 1)] for j in horizon])
    return F, H


def state_transform(x):
    """z = Ts(x), eq. (19): [q1, q1dot, q2, q2dot] -> [q1, q2, q1dot, q2dot]."""
    return x[0], x[2], x[1], x[3]


def inverse_state_transform(z):
    """x = Ts^-1(z), eq. (20)."""
    return z[0], z[2], z[1], z[3]


def advance(z, v, Ts: float):
    """z(k+1) = Ad z(k) + Bd v(k), eq. (4), written out in floats (the per-step path)."""
    half_Ts2 = 0.5 * Ts * Ts
    return (z[0] + Ts * z[2] + half_Ts2 * v[0], z[1] + Ts * z[3] + half_Ts2 * v[1],
            z[2] + Ts * v[0], z[3] + Ts * v[1])


def predicted_states(z, moves, Ts: float):
    """z(k|k), z(k+1|k), ..., one per move, from z(k) and the moves, eq. (15).

    For the variable technique `moves` is the previous step's optimal
    sequence, shifted: v(k+j-1|k-1) for j = 1..Nu-1.
    """
    states = [tuple(z)]
    for v in moves:
        states.append(advance(states[-1], v, Ts))
    return states
