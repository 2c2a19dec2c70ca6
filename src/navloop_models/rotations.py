"""Rotations on plain tuples: 3x3 matrices as row tuples, quaternions as (w, x, y, z).

Written on tuples and `math` rather than numpy because every function here runs several
times per communication step inside an FMU, where numpy's per-call overhead on 3-vectors
(about a microsecond per operation) would dominate the physics.

Conventions: a DCM C_ab resolves a vector given in frame b in frame a (v_a = C_ab v_b).
Elementary rotations `rot_x/y/z(angle)` return C_parent_child for a child frame turned by
+angle about the parent's axis.  A quaternion q_ab represents the same rotation as C_ab.
"""
from __future__ import annotations

import math

__all__ = ["add", "cross", "dcm_from_euler_zyx", "dcm_from_quat", "dot", "euler_zyx_from_dcm", "inverse3", "Mat",
           "mat_mul", "mat_t_vec", "mat_vec", "norm", "Quat", "quat_conj", "quat_from_dcm", "quat_from_rotvec",
           "quat_mul", "quat_normalize", "quat_rotate", "rot_x", "rot_y", "rot_z", "rotvec_from_quat", "scale", "sub",
           "transpose", "Vec"]

Vec = tuple[float, float, float]
Mat = tuple[Vec, Vec, Vec]
Quat = tuple[float, float, float, float]


def rot_x(a: float) -> Mat:
    """Elementary rotation C_parent_child for a child frame turned by +a about the parent's x axis.

    Parameters
    ----------
    a : float
        Angle, rad.

    Returns
    -------
    Mat
        The DCM.
    """
    c, s = math.cos(a), math.sin(a)
    return ((1.0, 0.0, 0.0), (0.0, c, -s), (0.0, s, c))


def rot_y(a: float) -> Mat:
    """Elementary rotation C_parent_child for a child frame turned by +a about the parent's y axis.

    Parameters
    ----------
    a : float
        Angle, rad.

    Returns
    -------
    Mat
        The DCM.
    """
    c, s = math.cos(a), math.sin(a)
    return ((c, 0.0, s), (0.0, 1.0, 0.0), (-s, 0.0, c))


def rot_z(a: float) -> Mat:
    """Elementary rotation C_parent_child for a child frame turned by +a about the parent's z axis.

    Parameters
    ----------
    a : float
        Angle, rad.

    Returns
    -------
    Mat
        The DCM.
    """
    c, s = math.cos(a), math.sin(a)
    return ((c, -s, 0.0), (s, c, 0.0), (0.0, 0.0, 1.0))


def mat_vec(m: Mat, v: Vec) -> Vec:
    """Matrix times vector m v.

    Parameters
    ----------
    m : Mat
        3x3 matrix (row tuples).
    v : Vec
        3-vector.

    Returns
    -------
    Vec
        m v.
    """
    return (m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
            m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
            m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2])


def mat_t_vec(m: Mat, v: Vec) -> Vec:
    """Transpose(m) @ v.

    Parameters
    ----------
    m : Mat
        3x3 matrix (row tuples).
    v : Vec
        3-vector.

    Returns
    -------
    Vec
        m^T v.
    """
    return (m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2])


def mat_mul(a: Mat, b: Mat) -> Mat:
    """Matrix product a b.

    Parameters
    ----------
    a, b : Mat
        3x3 matrices (row tuples).

    Returns
    -------
    Mat
        a b.
    """
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = a
    (b00, b01, b02), (b10, b11, b12), (b20, b21, b22) = b
    return ((a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21, a00 * b02 + a01 * b12 + a02 * b22),
            (a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21, a10 * b02 + a11 * b12 + a12 * b22),
            (a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21, a20 * b02 + a21 * b12 + a22 * b22))


def transpose(m: Mat) -> Mat:
    """Matrix transpose.

    Parameters
    ----------
    m : Mat
        3x3 matrix (row tuples).

    Returns
    -------
    Mat
        m^T.
    """
    return ((m[0][0], m[1][0], m[2][0]), (m[0][1], m[1][1], m[2][1]), (m[0][2], m[1][2], m[2][2]))


def inverse3(m: Mat) -> Mat:
    """Exact inverse of a 3x3 matrix (adjugate / determinant).

    Parameters
    ----------
    m : Mat
        3x3 matrix (row tuples).

    Returns
    -------
    Mat
        m^-1.

    Raises
    ------
    ValueError
        The determinant is exactly 0.
    """
    (a, b, c), (d, e, f), (g, h, i) = m
    co_a, co_b, co_c = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co_a + b * co_b + c * co_c
    if det == 0.0:
        raise ValueError("singular matrix")
    r = 1.0 / det
    return ((co_a * r, (c * h - b * i) * r, (b * f - c * e) * r),
            (co_b * r, (a * i - c * g) * r, (c * d - a * f) * r),
            (co_c * r, (b * g - a * h) * r, (a * e - b * d) * r))


def cross(a: Vec, b: Vec) -> Vec:
    """Cross product a x b.

    Parameters
    ----------
    a, b : Vec
        3-vectors.

    Returns
    -------
    Vec
        a x b.
    """
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a: Vec, b: Vec) -> float:
    """Dot product a . b.

    Parameters
    ----------
    a, b : Vec
        3-vectors.

    Returns
    -------
    float
        a . b.
    """
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def norm(a: Vec) -> float:
    """Euclidean norm |a|.

    Parameters
    ----------
    a : Vec
        3-vector.

    Returns
    -------
    float
        |a|.
    """
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


def add(a: Vec, b: Vec) -> Vec:
    """Vector sum a + b.

    Parameters
    ----------
    a, b : Vec
        3-vectors.

    Returns
    -------
    Vec
        a + b.
    """
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vec, b: Vec) -> Vec:
    """Vector difference a - b.

    Parameters
    ----------
    a, b : Vec
        3-vectors.

    Returns
    -------
    Vec
        a - b.
    """
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(k: float, a: Vec) -> Vec:
    """Vector a scaled by k.

    Parameters
    ----------
    k : float
        Factor.
    a : Vec
        3-vector.

    Returns
    -------
    Vec
        k a.
    """
    return (k * a[0], k * a[1], k * a[2])


def dcm_from_euler_zyx(yaw: float, pitch: float, roll: float) -> Mat:
    """C_nb of the 3-2-1 (yaw, pitch, roll) Euler sequence.

    Parameters
    ----------
    yaw, pitch, roll : float
        Euler angles psi, theta, phi, rad.

    Returns
    -------
    Mat
        C_nb.
    """
    return mat_mul(mat_mul(rot_z(yaw), rot_y(pitch)), rot_x(roll))


def euler_zyx_from_dcm(c: Mat) -> Vec:
    """(yaw, pitch, roll) of a C_nb, rad.

    Parameters
    ----------
    c : Mat
        C_nb.

    Returns
    -------
    Vec
        (yaw in (-pi, pi], pitch in [-pi/2, pi/2], roll in (-pi, pi]), rad.
    """
    pitch = -math.asin(max(-1.0, min(1.0, c[2][0])))
    roll = math.atan2(c[2][1], c[2][2])
    yaw = math.atan2(c[1][0], c[0][0])
    return yaw, pitch, roll


def quat_mul(p: Quat, q: Quat) -> Quat:
    """Hamilton product p q (q_ac = q_ab q_bc, as C_ac = C_ab C_bc).

    Parameters
    ----------
    p, q : Quat
        Quaternions (w, x, y, z).

    Returns
    -------
    Quat
        p q.
    """
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


def quat_conj(q: Quat) -> Quat:
    """Quaternion conjugate: q_ba of q_ab (the inverse of a unit quaternion).

    Parameters
    ----------
    q : Quat
        Quaternion (w, x, y, z).

    Returns
    -------
    Quat
        (w, -x, -y, -z).
    """
    return (q[0], -q[1], -q[2], -q[3])


def quat_normalize(q: Quat) -> Quat:
    """q divided by its norm.

    Parameters
    ----------
    q : Quat
        Non-zero quaternion (w, x, y, z).

    Returns
    -------
    Quat
        Unit quaternion.
    """
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def quat_from_rotvec(phi: Vec) -> Quat:
    """Quaternion of the rotation vector phi (exact, with a series near zero).

    Parameters
    ----------
    phi : Vec
        Rotation vector (axis times angle), rad.

    Returns
    -------
    Quat
        Unit quaternion (w, x, y, z).
    """
    a2 = phi[0] * phi[0] + phi[1] * phi[1] + phi[2] * phi[2]
    if a2 < 1e-12:
        # cos(a/2) and sin(a/2)/a to fourth order
        c = 1.0 - a2 / 8.0 + a2 * a2 / 384.0
        s = 0.5 - a2 / 48.0 + a2 * a2 / 3840.0
    else:
        a = math.sqrt(a2)
        c = math.cos(0.5 * a)
        s = math.sin(0.5 * a) / a
    return (c, s * phi[0], s * phi[1], s * phi[2])


def rotvec_from_quat(q: Quat) -> Vec:
    """Rotation vector of a unit quaternion (the inverse of `quat_from_rotvec`), angle in [0, pi].

    Parameters
    ----------
    q : Quat
        Unit quaternion (w, x, y, z); q and -q give the same vector.

    Returns
    -------
    Vec
        Rotation vector, rad.
    """
    w, x, y, z = q
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        k = 2.0
    else:
        k = 2.0 * math.atan2(s, w) / s
    return (k * x, k * y, k * z)


def dcm_from_quat(q: Quat) -> Mat:
    """The DCM C_ab of a unit quaternion q_ab.

    Parameters
    ----------
    q : Quat
        Unit quaternion (w, x, y, z).

    Returns
    -------
    Mat
        C_ab.
    """
    w, x, y, z = q
    return ((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
            (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
            (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)))


def quat_from_dcm(c: Mat) -> Quat:
    """Shepperd's method: numerically safe for every rotation.

    Parameters
    ----------
    c : Mat
        C_ab, orthonormal.

    Returns
    -------
    Quat
        Unit q_ab (w, x, y, z).
    """
    tr = c[0][0] + c[1][1] + c[2][2]
    if tr > 0.0:
        s = math.sqrt(tr + 1.0) * 2.0
        q = (0.25 * s, (c[2][1] - c[1][2]) / s, (c[0][2] - c[2][0]) / s, (c[1][0] - c[0][1]) / s)
    elif c[0][0] > c[1][1] and c[0][0] > c[2][2]:
        s = math.sqrt(1.0 + c[0][0] - c[1][1] - c[2][2]) * 2.0
        q = ((c[2][1] - c[1][2]) / s, 0.25 * s, (c[0][1] + c[1][0]) / s, (c[0][2] + c[2][0]) / s)
    elif c[1][1] > c[2][2]:
        s = math.sqrt(1.0 + c[1][1] - c[0][0] - c[2][2]) * 2.0
        q = ((c[0][2] - c[2][0]) / s, (c[0][1] + c[1][0]) / s, 0.25 * s, (c[1][2] + c[2][1]) / s)
    else:
        s = math.sqrt(1.0 + c[2][2] - c[0][0] - c[1][1]) * 2.0
        q = ((c[1][0] - c[0][1]) / s, (c[0][2] + c[2][0]) / s, (c[1][2] + c[2][1]) / s, 0.25 * s)
    return quat_normalize(q)


def quat_rotate(q: Quat, v: Vec) -> Vec:
    """Resolve v (given in the child frame) in the parent frame: C(q) v.

    Parameters
    ----------
    q : Quat
        Unit quaternion q_parent_child.
    v : Vec
        Vector in the child frame.

    Returns
    -------
    Vec
        v in the parent frame.
    """
    return mat_vec(dcm_from_quat(q), v)
