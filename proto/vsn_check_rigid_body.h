/* Structural check of an encoded vsn.rigid_body_t, run before the generated
 * decoder (which trusts num_bodies; see proto/vsn_check.h). */
#ifndef VSN_CHECK_RIGID_BODY_H
#define VSN_CHECK_RIGID_BODY_H

#ifdef __cplusplus
extern "C" {
#endif

/* 0 when buf[0..len) is a well-formed vsn.rigid_body_t (fingerprint, header,
 * 0 <= num_bodies <= MAX_BODIES, payload length exactly 40 + 62 n);
 * otherwise -1 and, when err is not NULL, a short reason in err (at most
 * errlen bytes, NUL-terminated). */
int vsn_rigid_body_check(const void *buf, int len, char *err, int errlen);

/* vsn_rigid_body_check, then the generated decode. 0 on success (free with
 * vsn_rigid_body_t_decode_cleanup), -1 on error. */
struct _vsn_rigid_body_t;
int vsn_rigid_body_decode_checked(const void *buf, int len, struct _vsn_rigid_body_t *msg,
                                  char *err, int errlen);

#ifdef __cplusplus
}
#endif
#endif
