/* run: vsn-edge from the parsed options to the exit code. Opens the source
 * (its frame size sizes everything else), allocates the detector, the mask
 * buffers, the publisher and the config subscriber once, then runs the frame
 * loop: detect, publish (LCM, CSV), save frames, learn a mask, apply the
 * host's configs, send the status, until the source ends, --frames are done
 * or SIGINT/SIGTERM. Nothing is allocated per frame. Errors are printed on
 * stderr as one "vsn-edge: ..." line. */
#ifndef VSN_EDGE_RUN_H
#define VSN_EDGE_RUN_H

#include "edge/options.h"

/* Returns the exit code: 0, or 1 (bad input, a failed source or output).
 * Files that are outputs are complete or absent. Installs handlers for
 * SIGINT and SIGTERM (they end the loop). */
int edge_run(const options_t *o);

#endif
