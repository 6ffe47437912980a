/* PGM frames (edge/pgm.c) and the file sources (edge/filesrc.c): header
 * parsing (comments, malformed and truncated files), 8/16-bit scaling,
 * atomic writes, directory name order, size changes, raw streams. */
#include <dirent.h>
#include <errno.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "edge/filesrc.h"
#include "edge/pgm.h"

/* Files of dir whose names end in ".partial" (temporaries left behind). */
static int count_partial(const char *dir) {
  DIR *d = opendir(dir);
  if (!d) return -1;
  int n = 0;
  struct dirent *e;
  while ((e = readdir(d)) != NULL) {
    size_t l = strlen(e->d_name);
    if (l > 8 && strcmp(e->d_name + l - 8, ".partial") == 0) n++;
  }
  closedir(d);
  return n;
}

static char tmpdir[64];

static void write_file(const char *name, const void *data, size_t n) {
  char p[256];
  snprintf(p, sizeof(p), "%s/%s", tmpdir, name);
  FILE *fp = fopen(p, "wb");
  assert_non_null(fp);
  assert_int_equal(fwrite(data, 1, n, fp), n);
  fclose(fp);
}

static void test_parse(void **state) {
  (void)state;
  pgm_header_t h;
  char err[128];
  const char ok8[] = "P5\n# made by a test\n3 2\n# another\n255\nABCDEF";
  assert_int_equal(pgm_parse((const uint8_t *)ok8, sizeof(ok8) - 1, &h, err, sizeof(err)), 0);
  assert_int_equal(h.width, 3);
  assert_int_equal(h.height, 2);
  assert_int_equal(h.maxval, 255);
  assert_int_equal(ok8[h.data_off], 'A');
  uint8_t px[6];
  pgm_to_8bit((const uint8_t *)ok8, &h, px, 3);
  assert_memory_equal(px, "ABCDEF", 6);
  /* 16-bit big-endian, maxval 1023 (a Y10 frame): scaled to 0..255. */
  const uint8_t ok16[] = {'P', '5', ' ', '2',  ' ',  '1',  ' ',  '1',
                          '0', '2', '3', '\n', 0x03, 0xff, 0x02, 0x00};
  assert_int_equal(pgm_parse(ok16, sizeof(ok16), &h, err, sizeof(err)), 0);
  assert_int_equal(h.maxval, 1023);
  pgm_to_8bit(ok16, &h, px, 2);
  assert_int_equal(px[0], 255);
  assert_int_equal(px[1], (512 * 255 + 511) / 1023);
  /* 8-bit with maxval 15: scaled up. */
  const uint8_t ok4[] = {'P', '5', '\n', '2', ' ', '1', '\n', '1', '5', '\n', 15, 5};
  assert_int_equal(pgm_parse(ok4, sizeof(ok4), &h, err, sizeof(err)), 0);
  pgm_to_8bit(ok4, &h, px, 2);
  assert_int_equal(px[0], 255);
  assert_int_equal(px[1], 85);
  struct {
    const char *data;
    const char *why;
  } bad[] = {
      {"P2\n1 1\n255\n0", "not a binary PGM"},  {"P5\n1\n", "malformed PGM header"},
      {"P5\n0 1\n255\nA", "size out of range"}, {"P5\n40000 1\n255\nA", "size out of range"},
      {"P5\n1 1\n0\nA", "maxval out of range"}, {"P5\n1 1\n70000\nA", "maxval out of range"},
      {"P5\n2 2\n255\nABC", "truncated"},       {"P5\n1 1\n65535\nA", "truncated"},
      {"P5\n1 1\n255", "no samples"},           {"", "not a binary PGM"},
  };
  for (size_t i = 0; i < sizeof(bad) / sizeof(bad[0]); i++) {
    err[0] = 0;
    assert_int_equal(
        pgm_parse((const uint8_t *)bad[i].data, strlen(bad[i].data), &h, err, sizeof(err)),
        -EINVAL);
    if (!strstr(err, bad[i].why)) fail_msg("case %zu: '%s' lacks '%s'", i, err, bad[i].why);
  }
}

/* Mutated and random headers never read out of bounds (ASan watches). */
static void test_parse_garbage(void **state) {
  (void)state;
  uint64_t r = 88172645463325252ULL;
  const char seed[] = "P5\n# c\n4 3\n255\n0123456789AB";
  for (int it = 0; it < 20000; it++) {
    size_t n = sizeof(seed) - 1;
    uint8_t *buf = malloc(64);
    assert_non_null(buf);
    memcpy(buf, seed, n);
    for (int k = 0; k < 1 + it % 4; k++) {
      r ^= r << 13, r ^= r >> 7, r ^= r << 17;
      size_t pos = r % n;
      const uint8_t pick[] = {'0', '9', ' ', '\n', '#', 'P', '5', 0, 255, (uint8_t)(r >> 32)};
      buf[pos] = pick[(r >> 40) % sizeof(pick)];
    }
    if (it % 3 == 0) n = (r >> 20) % (n + 1); /* also truncated */
    uint8_t *exact = malloc(n ? n : 1);       /* exactly n bytes: overreads trip ASan */
    assert_non_null(exact);
    memcpy(exact, buf, n);
    pgm_header_t h;
    if (pgm_parse(exact, n, &h, NULL, 0) == 0) {
      assert_true(h.data_off + (size_t)h.width * h.height * (h.maxval > 255 ? 2 : 1) <= n);
      uint8_t *out = malloc((size_t)h.width * h.height);
      assert_non_null(out);
      pgm_to_8bit(exact, &h, out, h.width);
      free(out);
    }
    free(exact);
    free(buf);
  }
}

static void test_write_read(void **state) {
  (void)state;
  uint8_t img[4 * 3];
  for (int i = 0; i < 12; i++) img[i] = (uint8_t)(i * 20);
  char p[256];
  snprintf(p, sizeof(p), "%s/w.pgm", tmpdir);
  /* A 3x3 view with stride 4. */
  assert_int_equal(pgm_write_8bit(p, img, 3, 3, 4), 0);
  assert_int_equal(count_partial(tmpdir), 0); /* the temporary was renamed */
  uint8_t buf[64];
  long n = pgm_read_file(p, buf, sizeof(buf));
  assert_true(n > 0);
  pgm_header_t h;
  assert_int_equal(pgm_parse(buf, (size_t)n, &h, NULL, 0), 0);
  const uint8_t want[9] = {0, 20, 40, 80, 100, 120, 160, 180, 200};
  assert_memory_equal(buf + h.data_off, want, 9);
  assert_int_equal(pgm_read_file(p, buf, 5), -EFBIG);
  assert_int_equal(pgm_read_file("/nonexistent/x.pgm", buf, sizeof(buf)), -ENOENT);
  assert_int_equal(pgm_write_8bit("/nonexistent/x.pgm", img, 3, 3, 4), -ENOENT);
}

static void test_images_in_name_order(void **state) {
  (void)state;
  char dir[128];
  snprintf(dir, sizeof(dir), "%s/seq", tmpdir);
  assert_int_equal(mkdir(dir, 0755), 0);
  char name[64];
  const char *names[] = {"seq/b.pgm", "seq/a.pgm", "seq/c.PGM", "seq/.hidden.pgm"};
  for (int i = 0; i < 4; i++) {
    char data[32];
    int l = snprintf(data, sizeof(data), "P5\n2 1\n255\n%c%c", 'a' + i, 'A' + i);
    write_file(names[i], data, (size_t)l);
  }
  write_file("seq/notes.txt", "hello", 5);
  filesrc_t s;
  char err[256];
  assert_int_equal(filesrc_open_images(&s, dir, 0, err, sizeof(err)), 0);
  assert_int_equal(s.n_names, 3);
  source_frame_t f;
  const char want[3] = {'b', 'a', 'c'}; /* contents of a.pgm, b.pgm, c.PGM */
  for (int i = 0; i < 3; i++) {
    assert_int_equal(filesrc_next(&s, &f, err, sizeof(err)), 1);
    assert_int_equal(f.index, i);
    assert_int_equal(f.img.width, 2);
    assert_int_equal(f.img.buf[0], want[i]);
    assert_int_equal(f.monotonic, 0);
  }
  assert_int_equal(filesrc_next(&s, &f, err, sizeof(err)), 0);
  filesrc_close(&s);
  /* A frame of another size stops the source with the file's name. */
  write_file("seq/d.pgm", "P5\n3 1\n255\nxyz", 14);
  assert_int_equal(filesrc_open_images(&s, dir, 0, err, sizeof(err)), 0);
  for (int i = 0; i < 3; i++) assert_int_equal(filesrc_next(&s, &f, err, sizeof(err)), 1);
  assert_int_equal(filesrc_next(&s, &f, err, sizeof(err)), -EINVAL);
  snprintf(name, sizeof(name), "seq/d.pgm: frame size differs");
  assert_non_null(strstr(err, name));
  filesrc_close(&s);
  /* No frames at all. */
  char empty[128];
  snprintf(empty, sizeof(empty), "%s/empty", tmpdir);
  assert_int_equal(mkdir(empty, 0755), 0);
  assert_int_equal(filesrc_open_images(&s, empty, 0, err, sizeof(err)), -ENOENT);
  assert_non_null(strstr(err, "no .pgm files"));
}

static void test_raw_stream(void **state) {
  (void)state;
  uint8_t data[2 * 6 + 3];
  for (int i = 0; i < (int)sizeof(data); i++) data[i] = (uint8_t)i;
  write_file("s.y8", data, sizeof(data));
  char p[128], err[256];
  snprintf(p, sizeof(p), "%s/s.y8", tmpdir);
  filesrc_t s;
  assert_int_equal(filesrc_open_raw(&s, p, 3, 2, 1000, err, sizeof(err)), 0);
  source_frame_t f;
  assert_int_equal(filesrc_next(&s, &f, err, sizeof(err)), 1);
  assert_int_equal(f.img.buf[5], 5);
  assert_int_equal(filesrc_next(&s, &f, err, sizeof(err)), 1);
  assert_int_equal(f.img.buf[0], 6);
  /* 3 bytes left: the end (the two whole frames were delivered), and said. */
  assert_int_equal(filesrc_next(&s, &f, err, sizeof(err)), 0);
  assert_int_equal((int)s.trailing, 3);
  filesrc_close(&s);
  assert_int_equal(filesrc_open_raw(&s, "/nonexistent.y8", 3, 2, 0, err, sizeof(err)), -ENOENT);
}

static int setup(void **state) {
  (void)state;
  snprintf(tmpdir, sizeof(tmpdir), "/tmp/vsn_test_pgm_XXXXXX");
  return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state) {
  (void)state;
  char cmd[128];
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", tmpdir);
  return system(cmd) == 0 ? 0 : -1;
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parse),      cmocka_unit_test(test_parse_garbage),
      cmocka_unit_test(test_write_read), cmocka_unit_test(test_images_in_name_order),
      cmocka_unit_test(test_raw_stream),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
