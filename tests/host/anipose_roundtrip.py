#!/usr/bin/env python3
"""aniposelib's own code on vsncal's anipose export (a helper of
tests/host/test_interop_cli.sh; runs in the project's venv, build/venv):
CameraGroup.load(calibration.toml), then CameraGroup.triangulate of every wand
marker seen by >= 2 cameras (the labelled blobs of a noise-free vsnsim
dataset), compared with the true marker positions moved into the
calibration's world (the reference camera's: x_ref = R0 x + t0). vsncal's own
calibration and triangulation of noise-free data reproduce those truths (its
calibrate reaches 0.000 mm), so this is the "same points" comparison.
Also checks that Pose2Sim's Calib.toml holds the same cameras.

usage: anipose_roundtrip.py DATASET_DIR calibration.toml Calib.toml TOLERANCE_M
Prints one line with the figures; exit 1 when a point is off by more.
"""
import csv
import sys

import cv2
import numpy as np
import toml
from aniposelib.cameras import CameraGroup


def main():
    ds, anipose_path, pose2sim_path, tol = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
    group = CameraGroup.load(anipose_path)
    C = len(group.cameras)

    fs = cv2.FileStorage(ds + "/truth/cameras.yaml", cv2.FILE_STORAGE_READ)
    R0 = fs.getNode("cam0").getNode("R").mat()
    t0 = fs.getNode("cam0").getNode("t").mat().ravel()

    truth = {}
    for r in csv.DictReader(open(ds + "/truth/wand.csv")):
        f = int(r["frame"])
        truth[(f, 0)] = np.array([float(r["ax"]), float(r["ay"]), float(r["az"])])
        truth[(f, 1)] = np.array([float(r["bx"]), float(r["by"]), float(r["bz"])])

    obs = {}
    for r in csv.DictReader(open(ds + "/truth/blobs_labelled.csv")):
        m = int(r["marker"])
        if m in (0, 1):
            obs.setdefault((int(r["frame"]), m), {})[int(r["camera"])] = (float(r["u"]), float(r["v"]))
    keys = sorted(k for k, v in obs.items() if len(v) >= 2)
    pts = np.full((C, len(keys), 2), np.nan)
    for j, k in enumerate(keys):
        for c, uv in obs[k].items():
            pts[c, j] = uv
    xyz = group.triangulate(pts)
    want = np.array([R0 @ truth[k] + t0 for k in keys])
    err = np.linalg.norm(xyz - want, axis=1)
    print("aniposelib triangulated %d wand markers (seen by >= 2 of %d cameras): max error %.3g m, "
          "RMS %.3g m" % (len(keys), C, err.max(), np.sqrt((err ** 2).mean())))

    p2s = toml.load(pose2sim_path)
    names = sorted(k for k in p2s if k != "metadata")
    assert len(names) == C, "Pose2Sim file has %d cameras, anipose %d" % (len(names), C)
    for name, cam in zip(names, group.cameras):
        d = p2s[name]
        assert np.allclose(d["matrix"], cam.get_camera_matrix(), rtol=0, atol=1e-9)
        assert np.allclose(d["rotation"], cam.get_rotation(), rtol=0, atol=1e-12)
        assert np.allclose(d["translation"], cam.get_translation(), rtol=0, atol=1e-12)
        assert d["size"] == list(cam.get_size())
        assert d["fisheye"] is False
    sys.exit(0 if len(keys) > 50 and err.max() < tol else 1)


if __name__ == "__main__":
    main()
