/* vsn-edge: the camera-board program. Frames from V4L2 or files -> blob
 * detector -> one vsn.blob_list_t per frame over LCM (+ status ~1/s, CSV,
 * saved frames). The command line is options.h's, the run run.h's.
 * Exit codes: 0 success, 1 bad input or runtime error, 2 usage. */
#include <stdio.h>

#include "edge/options.h"
#include "edge/run.h"

int main(int argc, char **argv) {
  options_t o;
  char err[512] = "";
  int rc = options_parse(argc, argv, &o, stdout, err, sizeof(err));
  if (rc == OPTIONS_DONE) return 0;
  if (rc < 0) {
    fprintf(stderr, "vsn-edge: %s\n", err);
    return 2;
  }
  return edge_run(&o);
}
