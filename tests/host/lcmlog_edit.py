#!/usr/bin/env python3
"""Edits an LCM event log (lcm-logger format) for the hostile-input tests.

  lcmlog_edit.py IN OUT OP EVENT [VALUE]
    datalen EVENT N     set event EVENT's data length field to N (the payload stays)
    datalen+ EVENT N    add N to it
    garbage EVENT N     insert N bytes of 0xAB after event EVENT
    stamp+ EVENT US     add US to event EVENT's receive time
    count               print the number of events
Event header: magic 0xEDA1DA01, event number int64, timestamp int64,
channel length int32, data length int32, all big-endian."""
import struct
import sys

MAGIC = 0xEDA1DA01


def events(buf):
    pos = 0
    while pos + 28 <= len(buf):
        magic, num, ts, cl, dl = struct.unpack_from(">IqqII", buf, pos)
        assert magic == MAGIC, "not a clean log"
        end = pos + 28 + cl + dl
        yield pos, end
        pos = end


def main():
    buf = bytearray(open(sys.argv[1], "rb").read())
    op = sys.argv[3]
    ev = list(events(buf))
    if op == "count":
        print(len(ev))
        return
    i, v = int(sys.argv[4]), int(sys.argv[5])
    start, end = ev[i]
    if op == "datalen":
        struct.pack_into(">I", buf, start + 24, v & 0xFFFFFFFF)
    elif op == "datalen+":
        (dl,) = struct.unpack_from(">I", buf, start + 24)
        struct.pack_into(">I", buf, start + 24, (dl + v) & 0xFFFFFFFF)
    elif op == "garbage":
        buf[end:end] = b"\xab" * v
    elif op == "stamp+":
        (ts,) = struct.unpack_from(">q", buf, start + 12)
        struct.pack_into(">q", buf, start + 12, ts + v)
    else:
        sys.exit("unknown op " + op)
    open(sys.argv[2], "wb").write(buf)


main()
