// MatchProjections (host/lib/estimators/projection_match.h): blobs matched to
// projected markers only when each is the other's clear nearest within the
// gate; merged blobs, close spurious blobs and far blobs are left out.
#include <vector>

#include <Eigen/Core>

#include "host/lib/estimators/projection_match.h"

#include "tests/cmocka_cxx.h"  // last

namespace {

using V = Eigen::Vector2d;

vsn::ProjectionMatchOptions Options(double gate, double margin) {
  vsn::ProjectionMatchOptions o;
  o.gate_px = gate;
  o.margin_px = margin;
  return o;
}

// Three markers well apart, a blob near each, in another order, and a
// spurious blob far away: every marker gets its own blob.
void test_isolated_markers(void** state) {
  (void)state;
  const std::vector<V> proj = {V(100, 100), V(130, 100), V(190, 100)};
  const std::vector<V> blobs = {V(191, 101), V(400, 300), V(99.5, 100.5), V(131, 99)};
  const std::vector<int> m = vsn::MatchProjections(proj, {1, 1, 1}, blobs, Options(6, 6));
  assert_int_equal(m[0], 2);
  assert_int_equal(m[1], 3);
  assert_int_equal(m[2], 0);
}

// Two markers 10 px apart (a far wand) with a blob at each: matched, although
// they are closer than three gates (the rule this replaced refused them).
void test_close_markers_distinct_blobs(void** state) {
  (void)state;
  const std::vector<V> proj = {V(100, 100), V(110, 100)};
  const std::vector<V> blobs = {V(100.5, 100), V(109.5, 100.5)};
  const std::vector<int> m = vsn::MatchProjections(proj, {1, 1}, blobs, Options(6, 6));
  assert_int_equal(m[0], 0);
  assert_int_equal(m[1], 1);
}

// One blob midway between two markers (merged): a guess either way, refused.
void test_merged_blob_refused(void** state) {
  (void)state;
  const std::vector<V> proj = {V(100, 100), V(104, 100)};
  const std::vector<V> blobs = {V(102, 100)};
  const std::vector<int> m = vsn::MatchProjections(proj, {1, 1}, blobs, Options(6, 6));
  assert_int_equal(m[0], -1);
  assert_int_equal(m[1], -1);
}

// A spurious blob beside the marker's blob (within the margin): refused; the
// same blob farther away (beyond the margin) leaves the match alone.
void test_runner_up_margin(void** state) {
  (void)state;
  const std::vector<V> proj = {V(100, 100)};
  std::vector<V> blobs = {V(101, 100), V(97, 100)};
  assert_int_equal(vsn::MatchProjections(proj, {1}, blobs, Options(6, 6))[0], -1);
  blobs[1] = V(94, 100);  // 6^2 - 1^2 = 35 < 36: still within the margin
  assert_int_equal(vsn::MatchProjections(proj, {1}, blobs, Options(6, 6))[0], -1);
  blobs[1] = V(90, 100);  // 100 - 1 >= 36
  assert_int_equal(vsn::MatchProjections(proj, {1}, blobs, Options(6, 6))[0], 0);
}

// Outside the gate, an invalid marker, no blobs: no match; an invalid
// marker's projection does not compete for a blob.
void test_gate_and_invalid(void** state) {
  (void)state;
  const std::vector<V> proj = {V(100, 100), V(103, 100)};
  const std::vector<V> far = {V(107, 100)};
  assert_int_equal(vsn::MatchProjections({proj[0]}, {1}, far, Options(6, 6))[0], -1);
  const std::vector<V> near = {V(100.5, 100)};
  const std::vector<int> m = vsn::MatchProjections(proj, {1, 0}, near, Options(6, 6));
  assert_int_equal(m[0], 0);
  assert_int_equal(m[1], -1);
  assert_int_equal(vsn::MatchProjections(proj, {1, 1}, {}, Options(6, 6))[0], -1);
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_isolated_markers),
      cmocka_unit_test(test_close_markers_distinct_blobs),
      cmocka_unit_test(test_merged_blob_refused),
      cmocka_unit_test(test_runner_up_margin),
      cmocka_unit_test(test_gate_and_invalid),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
