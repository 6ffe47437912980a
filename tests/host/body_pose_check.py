#!/usr/bin/env python3
"""Compares `vsncal track --bodies-csv` poses with vsnsim's bodies.csv truth.

usage: body_pose_check.py truth.csv poses.csv NAME=bodyK ...
Prints: rows, position RMS (mm), largest position error (mm), rotation
spread RMS and largest (deg: the body-frame offset R_true^T R_est about its
median, since the defined body frame differs from the simulator's by a
constant rotation), swaps (rows nearer to another true body than to their own).
"""
import csv
import math
import sys


def qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def qconj(q):
    return (q[0], -q[1], -q[2], -q[3])


def angle_deg(q):
    return math.degrees(2 * math.acos(min(1.0, abs(q[0]))))


def main():
    truth_path, poses_path = sys.argv[1], sys.argv[2]
    names = dict(a.split("=", 1) for a in sys.argv[3:])
    truth = {}
    for r in csv.DictReader(open(truth_path)):
        truth[(int(r["trigger"]), r["body"])] = (
            [float(r[k]) for k in ("x", "y", "z")], [float(r[k]) for k in ("qw", "qx", "qy", "qz")])
    bodies = sorted({b for (_, b) in truth})
    n = 0
    s2 = 0.0
    worst = 0.0
    swaps = 0
    offsets = {}
    for r in csv.DictReader(open(poses_path)):
        t = int(r["trigger"])
        own = names[r["body"]]
        p = [float(r[k]) for k in ("x", "y", "z")]
        q = [float(r[k]) for k in ("qw", "qx", "qy", "qz")]
        tp, tq = truth[(t, own)]
        e = math.dist(p, tp)
        nearest = min(bodies, key=lambda b: math.dist(p, truth[(t, b)][0]))
        swaps += nearest != own
        n += 1
        s2 += e * e
        worst = max(worst, e)
        offsets.setdefault(own, []).append(qmul(qconj(tq), q))
    spread = 0.0
    spread2 = 0.0
    for own, qs in offsets.items():
        ref = qs[len(qs) // 2]
        for q in qs:
            a = angle_deg(qmul(qconj(ref), q))
            spread = max(spread, a)
            spread2 += a * a
    print("%d %.4f %.4f %.4f %.4f %d" % (n, 1e3 * math.sqrt(s2 / max(1, n)), 1e3 * worst,
                                         math.sqrt(spread2 / max(1, n)), spread, swaps))


if __name__ == "__main__":
    main()
