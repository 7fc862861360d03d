"""The paper's planar robot (Fig. 1) in Pinocchio, built from its description alone; shared by
tests/python/test_pinocchio.py and bench/bench_python.py. Needs `pin` (import pinocchio)."""
import numpy as np
import pinocchio as pin

BASE = [0, 1, 2]  # x, y, theta0 in Pinocchio's v
JOINTS = [3, 4]  # q1, q2
MOMENTUM_ROWS = [0, 1, 5]  # linear x, linear y, angular z of the centroidal momentum


def _body(mass, cm_x, izz):
    # Planar motion about z only: the x and y moments do not enter; any positive value will do.
    return pin.Inertia(mass, np.array([cm_x, 0.0, 0.0]), np.diag([izz, izz, izz]))


def build_model(p):
    """Pinocchio model of Fig. 1: PX, PY, RZ base (the spacecraft on RZ), then joints 1 and 2 (RZ)."""
    m, inertia, length, r = (np.asarray(x, float) for x in (p.m, p.I, p.l, p.r))
    model = pin.Model()
    model.gravity = pin.Motion.Zero()
    eye = np.eye(3)
    jx = model.addJoint(0, pin.JointModelPX(), pin.SE3.Identity(), "base_x")
    jy = model.addJoint(jx, pin.JointModelPY(), pin.SE3.Identity(), "base_y")
    j0 = model.addJoint(jy, pin.JointModelRZ(), pin.SE3.Identity(), "base_theta0")
    model.appendBodyToJoint(j0, _body(m[0], 0.0, inertia[0]), pin.SE3.Identity())
    j1 = model.addJoint(j0, pin.JointModelRZ(), pin.SE3(eye, np.array([r[0], 0.0, 0.0])), "joint1")
    model.appendBodyToJoint(j1, _body(m[1], length[1], inertia[1]), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(eye, np.array([length[1] + r[1], 0.0, 0.0])), "joint2")
    model.appendBodyToJoint(j2, _body(m[2], length[2], inertia[2]), pin.SE3.Identity())
    assert model.nq == 5 and model.nv == 5
    return model, model.createData()


def _theta_to_pin(theta):
    th = np.asarray(theta, float)
    return np.array([th[0], th[1] - th[0], th[2] - th[1]])  # theta0, q1, q2


def _abs_from_rel(x):
    """(theta0, q1, q2)-type vector -> absolute (theta0, theta1, theta2)-type vector."""
    return np.array([x[0], x[0] + x[1], x[0] + x[1] + x[2]])


def _cm_fixed_position(model, data, rot):
    """Base translation (x, y) that puts the system CM at the origin, for rot = (theta0, q1, q2)."""
    q = np.concatenate([[0.0, 0.0], rot])
    c = pin.centerOfMass(model, data, q)
    return np.concatenate([-c[:2], rot])


def _solve_base(A, rhs_known, cols):
    """Solves A[:, cols] x = -rhs_known for the unknown entries cols."""
    return np.linalg.solve(A[:, cols], -rhs_known)


def cm_fixed_motion(model, data, rot, rot_dot, rot_ddot):
    """Full (q, v, a) with the given (theta0, q1, q2) motion and the base translation that keeps
    the system CM at the origin (zero linear momentum and zero rate of change), from Pinocchio."""
    q = _cm_fixed_position(model, data, rot)
    v = np.concatenate([[0.0, 0.0], rot_dot])
    Ag = pin.computeCentroidalMap(model, data, q)[:2]  # linear rows: M * (CM Jacobian)
    v[:2] = _solve_base(Ag, Ag @ v, [0, 1])
    a = np.concatenate([[0.0, 0.0], rot_ddot])
    dAg = pin.computeCentroidalMapTimeVariation(model, data, q, v)[:2]
    Ag = data.Ag[:2]
    a[:2] = _solve_base(Ag, Ag @ a + dAg @ v, [0, 1])
    return q, v, a


def free_floating_motion(model, data, rot, qj_dot, qj_ddot):
    """(q, v, a) with given joint angles/rates/accelerations and the base motion (x, y, theta0
    rates and accelerations) that keeps the linear AND angular momentum zero, from Pinocchio."""
    q = _cm_fixed_position(model, data, rot)
    v = np.concatenate([[0.0, 0.0, 0.0], qj_dot])
    Ag = pin.computeCentroidalMap(model, data, q)[MOMENTUM_ROWS]
    v[BASE] = _solve_base(Ag, Ag @ v, BASE)
    a = np.concatenate([[0.0, 0.0, 0.0], qj_ddot])
    dAg = pin.computeCentroidalMapTimeVariation(model, data, q, v)[MOMENTUM_ROWS]
    Ag = data.Ag[MOMENTUM_ROWS]
    a[BASE] = _solve_base(Ag, Ag @ a + dAg @ v, BASE)
    return q, v, a
