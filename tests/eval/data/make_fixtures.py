#!/usr/bin/env python3
"""Writes the synthetic fixtures of roft_eval's tests (tests/eval_metrics.cmake); no dependencies.

gt.csv          EuRoC/ASL ground truth (17 columns), 200 poses at 20 Hz along a 3-D figure eight
est_sim3.tum    TUM estimate: the ground truth in another frame (rotation, translation, scale 0.5),
                timestamps jittered by up to 2 ms, positions with up to 1 cm of deterministic noise
malformed.tum   line 4 has 7 fields instead of 8
disjoint.tum    timestamps 1000 s after the ground truth's
two_poses.tum   2 poses: too few for an alignment
"""
import math

T0 = 1403636580000000000
N = 200


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)


def rotate(q, v):
    w, x, y, z = quat_mul(quat_mul(q, (0.0,) + tuple(v)), (q[0], -q[1], -q[2], -q[3]))
    return (x, y, z)


def axis_angle(axis, angle):
    n = math.sqrt(sum(c * c for c in axis))
    s = math.sin(angle / 2) / n
    return (math.cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def noise(k, c):  # deterministic, in [-1, 1]
    return math.sin(12.9898 * k + 78.233 * c) * 43758.5453 % 2.0 - 1.0


gt = []
for k in range(N):
    t = T0 + k * 50_000_000
    s = 2 * math.pi * k / N
    p = (2.0 * math.sin(s), 1.0 * math.sin(2 * s), 0.3 * math.cos(s) + 1.0)
    q = axis_angle((0.1, 0.2, 1.0), s + 0.3)
    gt.append((t, p, q))

with open("gt.csv", "w") as f:
    f.write("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
            "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
            "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n")
    for t, p, q in gt:
        f.write("%d,%.9f,%.9f,%.9f,%.12f,%.12f,%.12f,%.12f,0,0,0,0,0,0,0,0,0\n" % ((t,) + p + q))

# est = S^-1(gt): p_est = 0.5 * R^T (p_gt - t) + noise, q_est = R^T q_gt
R = axis_angle((0.3, -0.5, 0.8), 1.1)
R_inv = (R[0], -R[1], -R[2], -R[3])
trans = (0.7, -1.2, 0.4)


def tum_row(t_ns, p, q):
    return "%d.%09d %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n" % ((t_ns // 10**9, t_ns % 10**9) + p + (q[1], q[2], q[3], q[0]))


with open("est_sim3.tum", "w") as f:
    f.write("# timestamp tx ty tz qx qy qz qw\n")
    for k, (t, p, q) in enumerate(gt):
        jitter = int(2_000_000 * noise(k, 0))
        d = rotate(R_inv, tuple(p[i] - trans[i] for i in range(3)))
        pe = tuple(0.5 * d[i] + 0.01 * noise(k, i + 1) for i in range(3))
        f.write(tum_row(t + jitter, pe, quat_mul(R_inv, q)))

rows = [tum_row(t, p, q) for t, p, q in gt[:6]]
with open("malformed.tum", "w") as f:
    f.write("# line 4 (the third pose) lacks qw\n")
    for k, r in enumerate(rows):
        f.write(r if k != 2 else " ".join(r.split()[:7]) + "\n")
with open("disjoint.tum", "w") as f:
    for t, p, q in gt:
        f.write(tum_row(t + 1000 * 10**9, p, q))
with open("two_poses.tum", "w") as f:
    for t, p, q in gt[10:12]:
        f.write(tum_row(t, p, q))
