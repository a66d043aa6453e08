"""Wheel markers of flexible (FFRF reduced-order) wheelsets, evaluated from the body's coordinates.

A wheel marker of a flexible wheelset is Exudyn's ``MarkerSuperElementRigid`` on a ring of rim nodes (weights
w_i, reference positions x_i, mode shapes Phi_i (3, m) of the body's m modes). Its kinematics are linear in the
modal coordinates eta (Exudyn's documentation of MarkerSuperElementRigid, alternative approach):

* local position          x_m = c + Phibar eta,   c = sum w_i x_i,   Phibar = sum w_i Phi_i
* local rotation vector   theta_m = Psibar eta,   Psibar = W^-1 sum w_i skew(p_i) Phi_i,  p_i = x_i - c,
                          W = -sum w_i skew(p_i)^2
* global position         p + A x_m;  velocity  pdot + A (omega_r x x_m + Phibar etadot)
* global angular velocity A (omega_r + Psibar etadot);  axle (marker y axis)  A exp(theta_m) e_y

with p, A, omega_r the floating frame's position, rotation and local angular velocity. A rotation-vector Lie
group node (``NodeRigidBodyRotVecLG``, the wheelsets' reference node) has omega_r itself as its velocity
coordinates, so the generalized forces of a force F and a torque T (global) at the marker are the transposed
jacobians: [F, x_m x (A^T F) + A^T T, Phibar^T A^T F + Psibar^T A^T T].

Why: Exudyn applies a load on such a marker through its jacobian, rebuilt from every ring node and mode at every
evaluation, twice per wheel (force and torque load) and per Runge-Kutta stage, plus a marker read per output.
That was about half of a flexible car's step. Here the three small matrices are built once, and the wheel states
and generalized forces of a wheelset are one compiled call each, handed to Exudyn by one force user function
over all such bodies' nodes (``WheelRailElement._load_object``). Exudyn's exponential-map refinements (the
tangent map of theta_m, of the order of theta_m, about 1e-5 rad here) are left out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


@dataclass(frozen=True)
class ModalWheel:
    """One wheel marker of a flexible wheelset, as the matrices of its kinematics (see the module)."""

    centre: np.ndarray      # (3,) c, m, body frame
    phi: np.ndarray         # (3, m) Phibar, m per modal coordinate
    psi: np.ndarray         # (3, m) Psibar, rad per modal coordinate

    @classmethod
    def of_marker(cls, mode_basis, reference_positions, nodes, weights) -> "ModalWheel":
        """From the body's mode basis (3 n, m), its mesh nodes' reference positions (3 n,) (m) and the marker's
        mesh nodes and weights (weights summing to 1)."""
        nodes = np.asarray(nodes, dtype=np.int64)
        w = np.asarray(weights, dtype=float)
        ref = np.asarray(reference_positions, dtype=float).reshape(-1, 3)[nodes]
        basis = np.asarray(mode_basis, dtype=float)
        shapes = np.stack([basis[3 * k:3 * k + 3] for k in nodes])          # (r, 3, m)
        centre = w @ ref
        phi = np.einsum("i,ijk->jk", w, shapes)
        W = np.zeros((3, 3))
        moment = np.zeros_like(phi)
        for wi, p, s in zip(w, ref - centre, shapes):
            sk = _skew(p)
            W -= wi * sk @ sk
            moment += wi * sk @ s
        return cls(centre, phi, np.linalg.solve(W, moment))


# The kernels below work on 3-vectors, 3 x 3 rotations and 3 x m mode matrices (m = 7 here). numba's `@` sends
# such tiny products to BLAS at about 110 ns each against 20 ns for the loops (measured), and the wheel states
# and loads are evaluated at every Runge-Kutta stage, so the products are written out.

@njit(cache=True)
def _matvec(a, x):
    """a (n, m) times x (m,)."""
    out = np.zeros(a.shape[0])
    for i in range(a.shape[0]):
        acc = 0.0
        for j in range(a.shape[1]):
            acc += a[i, j] * x[j]
        out[i] = acc
    return out


@njit(cache=True)
def _matTvec(a, x):
    """a (n, m) transposed times x (n,)."""
    return _matvec(a.T, x)


@njit(cache=True)
def _cross(a, b):
    out = np.empty(3)
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
    return out


@njit(cache=True)
def _rotation(v):
    """Rotation matrix of the rotation vector v (Rodrigues): I + s K + c1 K^2, with K^2 = v v^T - |v|^2 I."""
    a2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    a = np.sqrt(a2)
    out = np.eye(3)
    if a < 1e-300:
        return out
    s, c1 = np.sin(a) / a, (1.0 - np.cos(a)) / a2
    for i in range(3):
        for j in range(3):
            out[i, j] += c1 * v[i] * v[j]
        out[i, i] -= c1 * a2
    out[0, 1] -= s * v[2]
    out[0, 2] += s * v[1]
    out[1, 0] += s * v[2]
    out[1, 2] -= s * v[0]
    out[2, 0] -= s * v[1]
    out[2, 1] += s * v[0]
    return out


@njit(cache=True)
def _marker_frame(q, f, mi, n_modes, reference, centre, phi):
    """The floating frame's rotation A (frame coordinates from ``q[f]``, relative to ``reference`` (6,)) and the
    marker's local position x_m = c + Phibar eta (modal coordinates from ``q[mi]``)."""
    return _rotation(reference[3:] + q[f + 3:f + 6]), centre + _matvec(phi, q[mi:mi + n_modes])


@njit(cache=True)
def _marker_motion(q, q_t, f, mi, n_modes, reference, a, xm, phi):
    """The marker's global position p + A x_m and velocity pdot + A (omega_r x x_m + Phibar etadot)."""
    vloc = _cross(q_t[f + 3:f + 6], xm) + _matvec(phi, q_t[mi:mi + n_modes])
    return reference[:3] + q[f:f + 3] + _matvec(a, xm), q_t[f:f + 3] + _matvec(a, vloc)


@njit(cache=True)
def _add_marker_load(out, a, xm, phi, psi, force, torque):
    """Add to one body's generalized forces ``out`` (6 + n_modes) those of a global force and torque at the
    marker: [F, x_m x (A^T F) + A^T T, Phibar^T A^T F + Psibar^T A^T T]."""
    fl = _matTvec(a, force)
    tl = _matTvec(a, torque)
    out[:3] += force
    out[3:6] += _cross(xm, fl) + tl
    out[6:] += _matTvec(phi, fl) + _matTvec(psi, tl)


@njit(cache=True)
def modal_wheel_states(q, q_t, frame_index, modal_index, n_modes, reference, rows, centre, phi, psi,
                       pos, vel, om, axle):
    """Global position, velocity, angular velocity and axle direction (rows ``rows`` of the (n_wheels, 3)
    outputs) of the flexible wheels: wheel k belongs to the body whose floating frame's six coordinates start at
    ``frame_index[k]`` of the system's ODE2 coordinates ``q`` (displacement and rotation vector relative to
    ``reference[k]`` (6,)), and whose modal coordinates start at ``modal_index[k]``; ``centre`` (k, 3), ``phi``
    and ``psi`` (k, 3, n_modes) its marker's matrices."""
    for k in range(rows.size):
        f, mi, r = frame_index[k], modal_index[k], rows[k]
        A, xm = _marker_frame(q, f, mi, n_modes, reference[k], centre[k], phi[k])
        pos[r], vel[r] = _marker_motion(q, q_t, f, mi, n_modes, reference[k], A, xm, phi[k])
        om[r] = _matvec(A, q_t[f + 3:f + 6] + _matvec(psi[k], q_t[mi:mi + n_modes]))
        axle[r] = _matvec(A, np.ascontiguousarray(_rotation(_matvec(psi[k], q[mi:mi + n_modes]))[:, 1]))


@njit(cache=True)
def modal_wheel_forces(q, frame_index, modal_index, n_modes, reference, rows, centre, phi, psi, force, torque,
                       body_of, out):
    """Generalized forces (6 + n_modes per body, ``out`` (n_bodies, 6 + n_modes), overwritten) of the global
    forces and torques ``force``, ``torque`` (n_wheels, 3; N, N m) at the flexible wheels' markers (see
    :func:`modal_wheel_states`); ``body_of[k]`` the row of ``out`` of wheel k."""
    out[:] = 0.0
    for k in range(rows.size):
        f, mi = frame_index[k], modal_index[k]
        A, xm = _marker_frame(q, f, mi, n_modes, reference[k], centre[k], phi[k])
        _add_marker_load(out[body_of[k]], A, xm, phi[k], psi[k], force[rows[k]], torque[rows[k]])


@njit(cache=True)
def spring_loads(q, q_t, frame0, reference0, local0, frame1, modal1, n_modes, reference1, centre1, phi1,
                 stiffness, damping, offset, slot0, slot1, out):
    """Generalized forces of translational spring-dampers between rigid bodies and reduced-order flexible bodies
    (:mod:`models.springs`; here, beside the marker kinematics it uses, so numba's per-file cache stays
    consistent) into ``out`` (overwritten), one spring per row of the (n, 3) arrays:
    spring s joins the point ``local0[s]`` of the rigid body whose six coordinates start at ``frame0[s]`` of the
    coordinates ``q`` (displacement and rotation vector relative to ``reference0[s]``) to the axle box
    (``centre1[s]``, ``phi1[s]`` (3, n_modes)) of the flexible body whose frame coordinates start at
    ``frame1[s]`` and modal coordinates at ``modal1[s]``; ``stiffness``, ``damping`` (N/m, N s/m) and ``offset``
    (m) along marker 0's axes; the rigid body's forces go to ``out[slot0[s]:]``, the flexible body's to
    ``out[slot1[s]:]`` (frame, then modes)."""
    out[:] = 0.0
    rigid = np.zeros((3, 0))               # a rigid body's marker: one with no modes
    no_torque = np.zeros(3)
    no_rotation = np.zeros((3, n_modes))   # the springs carry no torque, so the axle box's rotation is not needed
    for s in range(frame0.size):
        f0, f1, m1 = frame0[s], frame1[s], modal1[s]
        a0, c0 = _marker_frame(q, f0, f0, 0, reference0[s], local0[s], rigid)
        p0, v0 = _marker_motion(q, q_t, f0, f0, 0, reference0[s], a0, c0, rigid)
        a1, x1 = _marker_frame(q, f1, m1, n_modes, reference1[s], centre1[s], phi1[s])
        p1, v1 = _marker_motion(q, q_t, f1, m1, n_modes, reference1[s], a1, x1, phi1[s])
        local = stiffness[s] * (_matTvec(a0, p1 - p0) - offset[s]) + damping[s] * _matTvec(a0, v1 - v0)
        force = _matvec(a0, local)               # on marker 0; minus it on marker 1
        _add_marker_load(out[slot0[s]:slot0[s] + 6], a0, c0, rigid, rigid, force, no_torque)
        _add_marker_load(out[slot1[s]:slot1[s] + 6 + n_modes], a1, x1, phi1[s], no_rotation, -force, no_torque)
