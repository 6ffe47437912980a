#!/usr/bin/env python3
"""Prints the rigid-body poses that `vsncal track --bodies` publishes.

Subscribes to VSN_BODIES (vsn.rigid_body_t) and prints one line per body and
frame: trigger, body id, flags, position (m), quaternion, standard deviations.

  python3 print_bodies.py                       # live, LCM's default URL
  python3 print_bodies.py --url 'file:///tmp/bodies.lcmlog?speed=0'   # a log
  python3 print_bodies.py --count 100           # stop after 100 frames

Needs the `lcm` Python package and the generated message types (`vsn`,
installed by `make install`; or PYTHONPATH=build/gen/python).
"""
import argparse
import select
import sys

import lcm

from vsn import rigid_body_pose_t, rigid_body_t

FLAGS = ((rigid_body_pose_t.FLAG_LOST, "lost"), (rigid_body_pose_t.FLAG_COASTING, "coasting"),
         (rigid_body_pose_t.FLAG_AMBIGUOUS, "ambiguous"))


def flag_text(flags):
    names = [name for bit, name in FLAGS if flags & bit]
    return "|".join(names) if names else "ok"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--url", default=None, help="LCM URL (default: LCM's default)")
    ap.add_argument("--count", type=int, default=0, help="stop after this many frames")
    ap.add_argument("--timeout", type=float, default=None,
                    help="stop after this many seconds without a message (default: 2 for a "
                    "file:// log, which has then ended; live: never)")
    args = ap.parse_args()
    if args.timeout is None and args.url and args.url.startswith("file://"):
        args.timeout = 2.0
    lc = lcm.LCM(args.url) if args.url else lcm.LCM()
    frames = [0]

    def on_bodies(channel, data):
        msg = rigid_body_t.decode(data)
        frames[0] += 1
        for b in msg.bodies:
            print("%d body %d %s pos %.4f %.4f %.4f quat %.5f %.5f %.5f %.5f std %.2f mm %.3f deg "
                  "markers %d cameras %d" % (msg.trigger, b.id, flag_text(b.flags), b.x, b.y, b.z,
                                             b.qw, b.qx, b.qy, b.qz, b.std_pos_mm, b.std_rot_deg,
                                             b.num_markers, b.num_cameras))
        sys.stdout.flush()

    lc.subscribe("VSN_BODIES", on_bodies)
    try:
        while args.count <= 0 or frames[0] < args.count:
            ready, _, _ = select.select([lc.fileno()], [], [], args.timeout)
            if not ready:
                break
            lc.handle()
    except (KeyboardInterrupt, IOError):
        pass
    print("# %d frames" % frames[0], file=sys.stderr)


if __name__ == "__main__":
    main()
