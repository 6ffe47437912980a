/* version: vsn-edge's version string, "vsn-edge <VSN_VERSION>" (--version and
 * the status message). Only version.c sees the generated header, so a new
 * commit rebuilds one object. */
#ifndef VSN_EDGE_VERSION_H
#define VSN_EDGE_VERSION_H

extern const char edge_version[];

#endif
