"""Joint torques of the paper's robot (Fig. 1) from first principles, for the limits tests and the bench:
positions of the three body CMs (system CM at the origin, no linear momentum), their kinetic energy,
theta0 eliminated with zero angular momentum (Routh: the Schur complement of the theta0 row), and the
Euler-Lagrange equations of the reduced Lagrangian L = 1/2 q_dot^T H(q) q_dot with dH/dq by central
differences. Nothing here calls ffplan's dynamics; vectorised over N samples."""
import numpy as np


def _ke_matrix(p, th):
    """3 x 3 kinetic-energy matrix in absolute rates at absolute angles th (N, 3)."""
    m, inertia, length, r = (np.asarray(x, float) for x in (p.m, p.I, p.l, p.r))
    th = np.atleast_2d(th)
    n = th.shape[0]
    e = lambda a: np.stack([np.cos(a), np.sin(a)], -1)  # noqa: E731
    ep = lambda a: np.stack([-np.sin(a), np.cos(a)], -1)  # noqa: E731
    # d(position)/d(theta_k) relative to the spacecraft CM: J[i][:, :, k] for bodies 0, 1, 2.
    J = np.zeros((3, n, 2, 3))
    J[1, :, :, 0] = r[0] * ep(th[:, 0])
    J[1, :, :, 1] = length[1] * ep(th[:, 1])
    J[2, :, :, 0] = r[0] * ep(th[:, 0])
    J[2, :, :, 1] = (length[1] + r[1]) * ep(th[:, 1])
    J[2, :, :, 2] = length[2] * ep(th[:, 2])
    Jc = (m[1] * J[1] + m[2] * J[2]) / m.sum()  # the system CM moves with the bodies; subtract it
    K = np.zeros((n, 3, 3))
    for i in range(3):
        Ji = J[i] - Jc
        K += m[i] * np.einsum("nak,nal->nkl", Ji, Ji)
    K += np.diag(inertia)
    return K


def reduced_inertia_fp(p, q):
    """H(q) (N, 2, 2): the KE matrix in (theta0, q1, q2) with theta0 eliminated by zero momentum."""
    q = np.atleast_2d(q)
    th = np.stack([np.zeros(len(q)), q[:, 0], q[:, 0] + q[:, 1]], -1)
    A = np.array([[1.0, 0, 0], [1, 1, 0], [1, 1, 1]])
    Kq = A.T @ _ke_matrix(p, th) @ A
    return Kq[:, 1:, 1:] - Kq[:, 1:, :1] * Kq[:, :1, 1:] / Kq[:, :1, :1]


def torques_fp(p, q, q_dot, q_ddot, h=1e-6):
    """tau = d/dt (H q_dot) - dL/dq = H q_ddot + sum_k dH/dq_k q_dot_k q_dot - 1/2 q_dot^T dH/dq_k q_dot."""
    q, qd, qdd = (np.atleast_2d(np.asarray(x, float)) for x in (q, q_dot, q_ddot))
    H = reduced_inertia_fp(p, q)
    dH = []
    for k in range(2):
        dq = np.zeros(2)
        dq[k] = h
        dH.append((reduced_inertia_fp(p, q + dq) - reduced_inertia_fp(p, q - dq)) / (2 * h))
    Hdot = dH[0] * qd[:, :1, None] + dH[1] * qd[:, 1:2, None]
    dLdq = np.stack([0.5 * np.einsum("ni,nij,nj->n", qd, dH[k], qd) for k in range(2)], -1)
    return np.einsum("nij,nj->ni", H, qdd) + np.einsum("nij,nj->ni", Hdot, qd) - dLdq


class ToppraOnPath:
    """toppra (needs `toppra`) on the path of a RetimedPlan: a cubic spline through its q(s) at the knots and 3
    points inside each interval, torque bounds through inv_dyn(q, q_dot, q_ddot), rate bounds q_dot_max."""

    def __init__(self, retimed, limits, inv_dyn):
        import logging

        import toppra
        import toppra.algorithm
        import toppra.constraint

        logging.getLogger("toppra").setLevel(logging.ERROR)
        self._algo, self._cons = toppra.algorithm, toppra.constraint
        s = retimed.knots
        sub = np.append(np.concatenate([np.linspace(s[i], s[i + 1], 5)[:-1] for i in range(len(s) - 1)]), 1.0)
        self.knots = s
        self.path = toppra.SplineInterpolator(sub, retimed.sample(retimed.time_at(sub)).q)
        self.vlim = np.array([[-v, v] for v in limits.q_dot_max])
        self.tlim = np.array([[-t, t] for t in limits.tau_max])
        self.inv_dyn = inv_dyn
        self.interpolation = toppra.constraint.DiscretizationType.Interpolation
        self.collocation = toppra.constraint.DiscretizationType.Collocation

    def profile(self, grid, scheme):
        """(grid points, s_dot at them): toppra's rest-to-rest profile (grid None: toppra's own grid)."""
        cons = [
            self._cons.JointVelocityConstraint(self.vlim),
            self._cons.JointTorqueConstraint(self.inv_dyn, self.tlim, np.zeros(2), discretization_scheme=scheme),
        ]
        inst = self._algo.TOPPRA(cons, self.path, gridpoints=grid, solver_wrapper="seidel")
        _, sd, _, _ = inst.compute_parameterization(0, 0, return_data=True)
        return inst.gridpoints, sd

    @staticmethod
    def duration(grid, sd):
        return float(np.sum(2 * np.diff(grid) / (sd[:-1] + sd[1:])))
