/* atomic_file: see atomic_file.h. */
#include "edge/atomic_file.h"

#include <errno.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static const char kSuffix[] = ".partial";

int atomic_file_open(atomic_file_t *a, const char *path, char *err, int errlen) {
  memset(a, 0, sizeof(*a));
  a->fd = -1;
  size_t n = strlen(path);
  if (n == 0 || n >= sizeof(a->path) || path[n - 1] == '/') {
    if (err && errlen > 0) snprintf(err, (size_t)errlen, "%.200s: not a usable file name", path);
    return -ENAMETOOLONG;
  }
  memcpy(a->path, path, n + 1);
  const char *slash = strrchr(path, '/');
  int dir_len = slash ? (int)(slash - path + 1) : 0;
  snprintf(a->tmp, sizeof(a->tmp), "%.*s.%s.XXXXXX%s", dir_len, path, path + dir_len, kSuffix);
  int fd = mkostemps(a->tmp, (int)sizeof(kSuffix) - 1, O_CLOEXEC);
  if (fd < 0) {
    int e = errno;
    if (err && errlen > 0)
      snprintf(err, (size_t)errlen, "%.200s: cannot create a temporary file: %s", path,
               strerror(e));
    a->tmp[0] = 0;
    return -e;
  }
  a->fd = fd;
  return 0;
}

FILE *atomic_file_stream(atomic_file_t *a) {
  if (!a->f && a->fd >= 0) a->f = fdopen(a->fd, "w");
  return a->f;
}

static mode_t file_mode(void) {
  mode_t mask = umask(022);
  umask(mask);
  return (mode_t)(0666 & ~mask);
}

int atomic_file_commit(atomic_file_t *a) {
  if (a->fd < 0) return -EBADF;
  int rc = 0;
  if (a->f && (fflush(a->f) != 0 || ferror(a->f))) rc = errno ? -errno : -EIO;
  if (rc == 0 && fsync(a->fd) != 0) rc = -errno;
  if (rc == 0 && fchmod(a->fd, file_mode()) != 0) rc = -errno;
  int c = a->f ? fclose(a->f) : close(a->fd);
  if (c != 0 && rc == 0) rc = -errno;
  a->f = NULL;
  a->fd = -1;
  if (rc == 0 && rename(a->tmp, a->path) != 0) rc = -errno;
  if (rc != 0) unlink(a->tmp);
  a->tmp[0] = 0;
  return rc;
}

void atomic_file_discard(atomic_file_t *a) {
  if (a->f)
    fclose(a->f);
  else if (a->fd >= 0)
    close(a->fd);
  a->f = NULL;
  a->fd = -1;
  if (a->tmp[0]) unlink(a->tmp);
  a->tmp[0] = 0;
}
