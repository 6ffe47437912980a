/* atomic_file: the edge's one way to write an output file (the --csv,
 * --save-frames and --learn-mask outputs). The data goes to a temporary
 * ".NAME.XXXXXX.partial" in the target's folder, created by mkostemps(3)
 * (O_CREAT|O_EXCL: a fresh name, never an existing file or a planted
 * symlink), and is renamed onto NAME when complete. Two writers of one name
 * never share a temporary, a reader never sees half a file, and a killed
 * run leaves a temporary recognisable by its name. (The host's equivalent is
 * vsn::AtomicFile in host/lib/util/io_util.h.) */
#ifndef VSN_EDGE_ATOMIC_FILE_H
#define VSN_EDGE_ATOMIC_FILE_H

#include <stdio.h>

typedef struct atomic_file {
  int fd;          /* the temporary, open for writing; -1 when closed */
  FILE *f;         /* a stdio stream on fd (atomic_file_stream), or NULL; owned */
  char path[1024]; /* final name */
  char tmp[1100];  /* the temporary's name */
} atomic_file_t;

/* Creates the temporary for path. 0, or -errno with a reason in err. */
int atomic_file_open(atomic_file_t *a, const char *path, char *err, int errlen);
/* A stdio stream on the temporary (opened once); NULL on failure. */
FILE *atomic_file_stream(atomic_file_t *a);
/* Flushes, fsyncs and closes the temporary (mode 0666 & ~umask), then
 * renames it onto the final name. 0, or -errno (the temporary is removed). */
int atomic_file_commit(atomic_file_t *a);
/* Closes and removes the temporary; nothing is renamed. */
void atomic_file_discard(atomic_file_t *a);

#endif
