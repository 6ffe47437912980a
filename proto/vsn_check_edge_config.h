/* Checked decoder of vsn.edge_config_t (VSN_CONFIG_<id>, VSN_CONFIG_all):
 * the structure (fingerprint, exact size) and every value the edge would
 * apply (field bits known and at least one, ranges of the fields set,
 * camera id, sequence > 0). A config that fails is never applied. */
#ifndef VSN_CHECK_EDGE_CONFIG_H
#define VSN_CHECK_EDGE_CONFIG_H

#ifdef __cplusplus
extern "C" {
#endif

enum { VSN_EDGE_CONFIG_BYTES = 8 + 38 }; /* the encoded size, fixed */

/* Limits of the fields (those of vsn-edge's command line). */
#define VSN_EDGE_CONFIG_MAX_THRESHOLD 255
#define VSN_EDGE_CONFIG_MAX_EXPOSURE_US 10000000
#define VSN_EDGE_CONFIG_MAX_GAIN 1e6f
#define VSN_EDGE_CONFIG_MAX_FRAME_RATE 10000.0f

/* 0 when buf[0..len) is a well-formed vsn.edge_config_t; otherwise -1 and,
 * when err is not NULL, a short reason in err (at most errlen bytes,
 * NUL-terminated). */
int vsn_edge_config_check(const void *buf, int len, char *err, int errlen);

/* The structural check, the generated decode, then the value checks. The
 * message has no pointers: nothing to free. 0 on success, -1 on error. */
struct _vsn_edge_config_t;
int vsn_edge_config_decode_checked(const void *buf, int len, struct _vsn_edge_config_t *msg,
                                   char *err, int errlen);

/* The value checks alone, on a decoded (or about to be encoded) message. */
int vsn_edge_config_check_values(const struct _vsn_edge_config_t *msg, char *err, int errlen);

#ifdef __cplusplus
}
#endif
#endif
