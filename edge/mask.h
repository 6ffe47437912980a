/* mask: the static mask of bright pixels the detector ignores (reflections,
 * lamps). Loaded from a PGM of the frame size (--mask), or learned from
 * frames with the wand out of view (--learn-mask, or a config from the
 * host): every pixel above the threshold in any learning frame, grown by a
 * few pixels. Masks are w*h bytes, row stride w, 255 (or any nonzero value)
 * where masked; the caller owns them. */
#ifndef VSN_EDGE_MASK_H
#define VSN_EDGE_MASK_H

#include <stdint.h>

#include "edge/blobs.h"

/* The margin (pixels, square) a learned mask is grown by. */
enum { MASK_GROW = 2 };

/* Reads the 8- or 16-bit PGM at path into mask (w*h bytes). Returns 0, or a
 * negative code with "PATH: reason" in err (a missing file, a bad header, a
 * size other than w x h). Allocates a read buffer: start-up only. */
int mask_load(const char *path, int w, int h, uint8_t *mask, char *err, int errlen);

/* Sets seen[y*width+x] = 1 where the frame's pixel is above thr (seen holds
 * f->width * f->height bytes). Nothing allocated. */
void mask_learn_frame(const blobs_frame_t *f, int thr, uint8_t *seen);

/* mask = the pixels of seen (w*h, nonzero = seen) grown by `grow` pixels in
 * x and y (a square), 255 where masked, 0 elsewhere. Nothing allocated. */
void mask_grow(const uint8_t *seen, int w, int h, int grow, uint8_t *mask);

#endif
