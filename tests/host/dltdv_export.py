#!/usr/bin/env python3
"""Writes a vsnsim dataset as the files DLTdv / easyWand / Argus users have
(a helper of tests/host/test_import_dltdv_cli.sh, independent of vsncal's own
code so the import is checked against a second reading of the conventions):

  PREFIX_wand_xypts.csv   pt1 = wand marker A, pt2 = marker B (truth/blobs_labelled.csv),
                          one row per frame, NaN where missing, 1-based pixels
  PREFIX_bkgd_xypts.csv   points.csv, three background points per row
  PREFIX_profile.txt      easyWand camera profile: camera focal width height ppx ppy
                          model k1 k2 t1 t2 k3 (focal = mean of fx and fy)

usage: dltdv_export.py DATASET_DIR PREFIX [top-left|bottom-left]
Only the standard library: the test runs without the project's venv.
"""
import csv
import math
import re
import sys


def read_matrix(text, key):
    m = re.search(key + r":\s*!!opencv-matrix.*?data:\s*\[([^\]]*)\]", text, re.S)
    return [float(x) for x in m.group(1).replace("\n", " ").split(",")]


def read_camera(path):
    text = open(path).read()
    width = int(re.search(r"image_width:\s*(\d+)", text).group(1))
    height = int(re.search(r"image_height:\s*(\d+)", text).group(1))
    K = read_matrix(text, "camera_matrix")
    d = read_matrix(text, "distortion_coefficients")
    return width, height, K, d


def main():
    ds, prefix = sys.argv[1], sys.argv[2]
    origin = sys.argv[3] if len(sys.argv) > 3 else "top-left"
    cams = []
    i = 0
    while True:
        try:
            cams.append(read_camera("%s/cameras/cam%d.yaml" % (ds, i)))
        except FileNotFoundError:
            break
        i += 1
    C = len(cams)

    def to_dlt(cam, u, v):
        h = cams[cam][1]
        return (u + 1.0, h - v) if origin == "bottom-left" else (u + 1.0, v + 1.0)

    with open(prefix + "_profile.txt", "w") as f:
        for c, (w, h, K, d) in enumerate(cams):
            ppx, ppy = to_dlt(c, K[2], K[5])
            p1 = -d[2] if origin == "bottom-left" else d[2]
            f.write("%d %.10f %d %d %.10f %.10f 1 %.12g %.12g %.12g %.12g %.12g\n" %
                    (c + 1, 0.5 * (K[0] + K[4]), w, h, ppx, ppy, d[0], d[1], p1, d[3], d[4]))

    def header(P):
        return ",".join("pt%d_cam%d_%s" % (p + 1, c + 1, a)
                        for p in range(P) for c in range(C) for a in "XY")

    rows = {}
    for r in csv.DictReader(open(ds + "/truth/blobs_labelled.csv")):
        marker = int(r["marker"])
        if marker not in (0, 1):
            continue
        rows.setdefault(int(r["frame"]), {})[(marker, int(r["camera"]))] = (
            float(r["u"]), float(r["v"]))
    frames = max(rows) + 1
    with open(prefix + "_wand_xypts.csv", "w") as f:
        f.write(header(2) + "\n")
        for fr in range(frames):
            cells = []
            for p in range(2):
                for c in range(C):
                    uv = rows.get(fr, {}).get((p, c))
                    if uv is None:
                        cells += ["NaN", "NaN"]
                    else:
                        cells += ["%.10f" % x for x in to_dlt(c, *uv)]
            f.write(",".join(cells) + "\n")

    points = {}
    for r in csv.DictReader(open(ds + "/points.csv")):
        points.setdefault(int(r["point"]), {})[int(r["camera"])] = (float(r["u"]), float(r["v"]))
    ids = sorted(points)
    P = 3
    with open(prefix + "_bkgd_xypts.csv", "w") as f:
        f.write(header(P) + "\n")
        for k in range(0, len(ids), P):
            cells = []
            for p in range(P):
                obs = points[ids[k + p]] if k + p < len(ids) else {}
                for c in range(C):
                    uv = obs.get(c)
                    cells += ["NaN", "NaN"] if uv is None else ["%.10f" % x for x in to_dlt(c, *uv)]
            f.write(",".join(cells) + "\n")


if __name__ == "__main__":
    main()
