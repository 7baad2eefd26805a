"""An independent numpy model of the Puma 560 from the thesis' Appendix A (Tables A.1–A.4),
used by the tests as a second opinion on the Rust kinematics and dynamics."""

import numpy as np

DEG = np.pi / 180.0
# Table A.1 (alpha[i-1] deg, a[i-1] m, d[i] m), Craig's modified DH; theta[i] = q[i].
DH = [(0, 0, 0), (-90, 0, 0), (0, 0.4318, 0.14909), (90, -0.02032, 0.4318), (-90, 0, 0), (90, 0, 0)]
# Table A.2: centre of mass in link frame i (m) and masses (kg).
COM = np.array(
    [
        [0.0, -0.054, 0.0],
        [0.1398, 0.0, 0.14909],
        [-0.00032, -0.197, 0.0],
        [0.0, 0.0, -0.057],
        [0.0, -0.007, 0.0],
        [0.0, 0.0, 0.03725],
    ]
)
MASS = np.array([10.521, 15.781, 8.767, 1.052, 1.052, 0.351])
# Table A.3: principal moments about the centre of mass (products are zero), kg m².
INERTIA = [
    np.diag(d)
    for d in [
        (1.6120, 0.5091, 1.6120),
        (0.4898, 8.0783, 8.2672),
        (3.3768, 0.3009, 3.3768),
        (0.1810, 0.1810, 0.1273),
        (0.0735, 0.0735, 0.1273),
        (0.0071, 0.0071, 0.0141),
    ]
]
# Table A.4: (frame, local position) of the significant points g and interesting points l.
POINTS = {
    "g1": (2, (0.0, 0.0, 0.255)),
    "g2": (3, (0.0, 0.0, 0.105)),
    "g3": (3, (0.0, -0.351, 0.0)),
    "g4": (6, (0.0, 0.0, 0.267)),
    "l1": (2, (-0.229, 0.0, 0.255)),
    "l2": (3, (0.0, 0.1, 0.0)),
    "l3": (4, (0.0, 0.0, -0.081)),
    "l4": (5, (0.0, 0.0, 0.0)),
}
# Table A.5, degrees.
LIMITS_DEG = [(-160, 160), (-215, 35), (-45, 225), (-140, 140), (-100, 100), (-266, 266)]
GRAVITY = 9.81
EXAMPLE1_START = np.array([59.09, -145.38, 13.03, 1.13, 31.68, 0.0]) * DEG
EXAMPLE1_GOAL = np.array([-34.65, -169.14, 58.56, 0.0, 15.78, 0.0]) * DEG


def mdh(alpha, a, d, theta):
    """T(i-1 -> i) = RotX(alpha) TransX(a) RotZ(theta) TransZ(d)."""
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0, 0, 0, 1],
        ]
    )


def link_transforms(q):
    return [mdh(alpha * DEG, a, d, qi) for (alpha, a, d), qi in zip(DH, q)]


def frames(q):
    t = np.eye(4)
    out = [t]
    for ti in link_transforms(q):
        t = t @ ti
        out.append(t)
    return np.array(out)


def points(q):
    f = frames(q)
    return {n: (f[k] @ np.array([*p, 1.0]))[:3] for n, (k, p) in POINTS.items()}


def tool_pose(q):
    t = np.eye(4)
    t[2, 3] = 0.267
    return frames(q)[6] @ t


def rnea(q, qd, qdd, gravity=GRAVITY):
    """Craig's Newton–Euler recursions (eq. 2.30–2.38) with the link data of Tables A.2–A.3;
    gravity along −z0 is a base acceleration of +g along z0."""
    n = 6
    ts = link_transforms(q)
    z = np.array([0.0, 0.0, 1.0])
    w, wd, vd = np.zeros(3), np.zeros(3), np.array([0.0, 0.0, gravity])
    F, N = [], []
    for i in range(n):
        r, p = ts[i][:3, :3], ts[i][:3, 3]
        rt = r.T
        vd = rt @ (np.cross(wd, p) + np.cross(w, np.cross(w, p)) + vd)
        wd = rt @ wd + np.cross(rt @ w, qd[i] * z) + qdd[i] * z
        w = rt @ w + qd[i] * z
        vc = np.cross(wd, COM[i]) + np.cross(w, np.cross(w, COM[i])) + vd
        F.append(MASS[i] * vc)
        N.append(INERTIA[i] @ wd + np.cross(w, INERTIA[i] @ w))
    tau = np.zeros(n)
    f, nn = np.zeros(3), np.zeros(3)
    for i in reversed(range(n)):
        if i + 1 < n:
            r, p = ts[i + 1][:3, :3], ts[i + 1][:3, 3]
        else:
            r, p = np.eye(3), np.zeros(3)
        fi = r @ f + F[i]
        ni = N[i] + r @ nn + np.cross(COM[i], F[i]) + np.cross(p, r @ f)
        f, nn = fi, ni
        tau[i] = nn @ z
    return tau


def mass_matrix(q):
    m = np.zeros((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = 1.0
        m[:, j] = rnea(q, np.zeros(6), e, gravity=0.0)
    return m


def random_config(rng):
    lo, hi = np.array(LIMITS_DEG, float).T * DEG
    return rng.uniform(lo, hi)
