/* mask (edge/mask.h) on small images: mask_learn_frame() marks the pixels
 * strictly above the threshold, row stride honoured, accumulating over
 * frames; mask_grow() grows them by a square margin clipped at the borders
 * (expected masks written out by hand); mask_load() reads a PGM of the frame
 * size and refuses another size, a missing file and a bad header with one
 * line naming the file. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <errno.h>
#include <unistd.h>

#include "edge/mask.h"
#include "edge/pgm.h"

enum { W = 7, H = 5 };

/* Compares a mask with a picture: '#' = 255, '.' = 0, one string per row. */
static void assert_mask(const uint8_t *mask, const char *const rows[H]) {
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      const int want = rows[y][x] == '#' ? 255 : 0;
      if (mask[y * W + x] != want)
        fail_msg("pixel (%d,%d) is %d, want %d", x, y, mask[y * W + x], want);
    }
}

static void test_learn_frame(void **state) {
  (void)state;
  /* A 7x5 frame in a buffer of stride 9: the two bytes past each row are
   * bright and must be ignored. */
  uint8_t pix[9 * H];
  memset(pix, 10, sizeof(pix));
  for (int y = 0; y < H; y++) pix[y * 9 + 7] = pix[y * 9 + 8] = 250;
  pix[1 * 9 + 2] = 41; /* above 40 */
  pix[3 * 9 + 6] = 40; /* equal: not bright */
  pix[4 * 9 + 0] = 255;
  blobs_frame_t f = {W, H, 9, pix};
  uint8_t seen[W * H];
  memset(seen, 0, sizeof(seen));
  mask_learn_frame(&f, 40, seen);
  for (int i = 0; i < W * H; i++) {
    const int want = i == 1 * W + 2 || i == 4 * W + 0;
    if (seen[i] != want) fail_msg("seen[%d] = %d, want %d", i, seen[i], want);
  }
  /* A second frame adds its pixels; the first frame's stay. */
  memset(pix, 10, sizeof(pix));
  pix[0 * 9 + 6] = 200;
  mask_learn_frame(&f, 40, seen);
  assert_int_equal(seen[1 * W + 2], 1);
  assert_int_equal(seen[4 * W + 0], 1);
  assert_int_equal(seen[0 * W + 6], 1);
  int n = 0;
  for (int i = 0; i < W * H; i++) n += seen[i];
  assert_int_equal(n, 3);
}

static void test_grow(void **state) {
  (void)state;
  uint8_t seen[W * H], mask[W * H];
  memset(seen, 0, sizeof(seen));
  memset(mask, 7, sizeof(mask)); /* stale contents are overwritten */
  seen[0 * W + 0] = 1;           /* a corner: clipped */
  seen[2 * W + 4] = 1;           /* inside */
  mask_grow(seen, W, H, 1, mask);
  static const char *const grown1[H] = {
      "##.....",  //
      "##.###.",  //
      "...###.",  //
      "...###.",  //
      ".......",  //
  };
  assert_mask(mask, grown1);

  mask_grow(seen, W, H, 0, mask);
  static const char *const grown0[H] = {
      "#......",  //
      ".......",  //
      "....#..",  //
      ".......",  //
      ".......",  //
  };
  assert_mask(mask, grown0);

  /* The margin vsn-edge uses, from one pixel at the right border. */
  memset(seen, 0, sizeof(seen));
  seen[2 * W + 6] = 1;
  mask_grow(seen, W, H, MASK_GROW, mask);
  static const char *const grown2[H] = {
      "....###",  //
      "....###",  //
      "....###",  //
      "....###",  //
      "....###",  //
  };
  assert_mask(mask, grown2);

  memset(seen, 0, sizeof(seen));
  mask_grow(seen, W, H, MASK_GROW, mask);
  for (int i = 0; i < W * H; i++) assert_int_equal(mask[i], 0);
}

static void test_load(void **state) {
  (void)state;
  char dir[] = "/tmp/vsn_mask_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char path[256], err[512], want[600];
  uint8_t pix[W * H], mask[W * H];
  for (int i = 0; i < W * H; i++) pix[i] = (uint8_t)(i % 3 ? 0 : 255);
  snprintf(path, sizeof(path), "%s/mask.pgm", dir);
  assert_int_equal(pgm_write_8bit(path, pix, W, H, W), 0);
  memset(mask, 1, sizeof(mask));
  assert_int_equal(mask_load(path, W, H, mask, err, sizeof(err)), 0);
  assert_memory_equal(mask, pix, sizeof(pix));

  /* Another size than the frames'. */
  assert_int_equal(mask_load(path, 8, 5, mask, err, sizeof(err)), -EINVAL);
  snprintf(want, sizeof(want), "%s: mask is 7x5, frames are 8x5", path);
  assert_string_equal(err, want);

  /* No such file. */
  char missing[300];
  snprintf(missing, sizeof(missing), "%s/none.pgm", dir);
  assert_int_equal(mask_load(missing, W, H, mask, err, sizeof(err)), -ENOENT);
  snprintf(want, sizeof(want), "%s: No such file or directory", missing);
  assert_string_equal(err, want);

  /* Not a PGM. */
  char text[300];
  snprintf(text, sizeof(text), "%s/text.pgm", dir);
  FILE *f = fopen(text, "w");
  assert_non_null(f);
  fputs("hello\n", f);
  fclose(f);
  assert_int_equal(mask_load(text, W, H, mask, err, sizeof(err)), -EINVAL);
  assert_true(strncmp(err, text, strlen(text)) == 0 && err[strlen(text)] == ':');
  assert_null(strchr(err, '\n'));

  /* An empty file. */
  f = fopen(text, "w");
  assert_non_null(f);
  fclose(f);
  assert_int_equal(mask_load(text, W, H, mask, err, sizeof(err)), -EINVAL);
  assert_true(strncmp(err, text, strlen(text)) == 0);

  char cmd[300];
  snprintf(cmd, sizeof(cmd), "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_learn_frame),
      cmocka_unit_test(test_grow),
      cmocka_unit_test(test_load),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
