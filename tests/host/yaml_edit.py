#!/usr/bin/env python3
"""Edits an OpenCV FileStorage YAML file (calibration.yaml, truth/cameras.yaml)
textually for the hostile-input tests.

  yaml_edit.py IN OUT set KEY VALUE           top-level scalar KEY: VALUE
  yaml_edit.py IN OUT matrix CAM KEY DT DATA  cam CAM's matrix KEY: dt DT, data [DATA]
  yaml_edit.py IN OUT shape CAM KEY ROWS COLS cam CAM's matrix KEY: rows, cols (data kept)
"""
import re
import sys

src, dst, op = sys.argv[1], sys.argv[2], sys.argv[3]
text = open(src).read()


def matrix_span(cam, key):
    c = re.search(r"^%s:\n" % re.escape(cam), text, re.M)
    m = re.compile(r"^   %s: !!opencv-matrix\n(      .*\n)+" % re.escape(key), re.M).search(text, c.end())
    return m.start(), m.end()


if op == "set":
    key, value = sys.argv[4], sys.argv[5]
    text, n = re.subn(r"^%s: .*$" % re.escape(key), "%s: %s" % (key, value), text, count=1, flags=re.M)
    assert n == 1, key
elif op == "matrix":
    cam, key, dt, data = sys.argv[4:8]
    a, b = matrix_span(cam, key)
    block = text[a:b]
    block = re.sub(r"dt: \w+", "dt: " + dt, block)
    block = re.sub(r"data: \[[^\]]*\]", "data: [ " + data + " ]", block, flags=re.S)
    text = text[:a] + block + text[b:]
elif op == "shape":
    cam, key, rows, cols = sys.argv[4:8]
    a, b = matrix_span(cam, key)
    block = re.sub(r"rows: \d+", "rows: " + rows, text[a:b])
    block = re.sub(r"cols: \d+", "cols: " + cols, block)
    text = text[:a] + block + text[b:]
else:
    sys.exit("unknown op " + op)
open(dst, "w").write(text)
