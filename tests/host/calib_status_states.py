#!/usr/bin/env python3
"""Prints one camera's state sequence from the vsn.calib_status_t messages
(VSN_CALIB_STATUS) of an LCM event log, repeats collapsed:

  calib_status_states.py LOG CAMERA     ->  "ok suspect bumped recovering ok"

Standard library only (the tests' venv need not have lcm). Encoding: 8-byte
fingerprint, header 38 bytes (trigger, t_realtime_us, t_host_us int64,
generation int32, sigma_px, false_alarms_per_hour float, num_cameras int16),
then 31 bytes per camera (camera int16, state int8, ...), big-endian; see
proto/vsn_calib_status_t.lcm."""
import struct
import sys

MAGIC = 0xEDA1DA01
NAMES = {0: "ok", 1: "suspect", 2: "bumped", 3: "recovering", 4: "unused"}


def main():
    buf = open(sys.argv[1], "rb").read()
    want = int(sys.argv[2])
    seq = []
    pos = 0
    while pos + 28 <= len(buf):
        magic, _, _, cl, dl = struct.unpack_from(">IqqII", buf, pos)
        if magic != MAGIC:
            sys.exit("%s: bad event at byte %d" % (sys.argv[1], pos))
        channel = buf[pos + 28:pos + 28 + cl].decode("ascii", "replace")
        data = buf[pos + 28 + cl:pos + 28 + cl + dl]
        pos += 28 + cl + dl
        if channel != "VSN_CALIB_STATUS" or len(data) < 46:
            continue
        (n,) = struct.unpack_from(">h", data, 44)
        if len(data) != 46 + 31 * n:
            sys.exit("%s: a VSN_CALIB_STATUS message of %d bytes for %d cameras" %
                     (sys.argv[1], len(data), n))
        for i in range(n):
            cam, state = struct.unpack_from(">hb", data, 46 + 31 * i)
            if cam == want:
                name = NAMES.get(state, "bad%d" % state)
                if not seq or seq[-1] != name:
                    seq.append(name)
    print(" ".join(seq))


if __name__ == "__main__":
    main()
