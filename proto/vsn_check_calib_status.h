/* Structural check of an encoded vsn.calib_status_t, run before the generated
 * decoder (which trusts num_cameras; see proto/vsn_check.h). */
#ifndef VSN_CHECK_CALIB_STATUS_H
#define VSN_CHECK_CALIB_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

/* 0 when buf[0..len) is a well-formed vsn.calib_status_t (fingerprint,
 * header, 0 <= num_cameras <= MAX_CAMERAS, payload length exactly 38 + 31 n,
 * every state 0..4); otherwise -1 and, when err is not NULL, a short reason
 * in err (at most errlen bytes, NUL-terminated). */
int vsn_calib_status_check(const void *buf, int len, char *err, int errlen);

/* vsn_calib_status_check, then the generated decode. 0 on success (free with
 * vsn_calib_status_t_decode_cleanup), -1 on error. */
struct _vsn_calib_status_t;
int vsn_calib_status_decode_checked(const void *buf, int len, struct _vsn_calib_status_t *msg,
                                    char *err, int errlen);

#ifdef __cplusplus
}
#endif
#endif
