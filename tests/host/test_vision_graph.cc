// Vision graph: INF edges, Dijkstra (shortest summed RMS, deterministic ties),
// components, and pose chaining along the paths (eq. 12) against known poses.
#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "host/lib/calib/vision_graph.h"

#include "tests/cmocka_cxx.h"  // last

using vsn::PairCalibration;
using vsn::Rigid3d;
using vsn::VisionGraph;

namespace {

Rigid3d RandomPose(std::mt19937 *rng) {
  std::normal_distribution<double> n(0, 1);
  Eigen::Quaterniond q(n(*rng), n(*rng), n(*rng), n(*rng));
  return Rigid3d(q.normalized(), Eigen::Vector3d(n(*rng), n(*rng), n(*rng)));
}

PairCalibration Pair(int a, int b, double rms, const std::vector<Rigid3d> &cam_from_ref,
                     int common = 100) {
  PairCalibration p;
  p.cam_a = a;
  p.cam_b = b;
  p.ok = true;
  p.rms_px = rms;
  p.num_common_frames = common;
  p.num_used_frames = common;
  p.b_from_a = cam_from_ref[b] * cam_from_ref[a].Inverse();
  return p;
}

void test_dijkstra_and_chaining(void **) {
  std::mt19937 rng(3);
  std::vector<Rigid3d> truth(5);
  truth[0] = Rigid3d();
  for (int i = 1; i < 5; ++i) truth[i] = RandomPose(&rng);
  std::vector<PairCalibration> pairs = {
      Pair(0, 1, 0.3, truth),    Pair(1, 2, 0.3, truth), Pair(0, 2, 0.7, truth),
      Pair(2, 3, 0.2, truth),    Pair(3, 4, 0.2, truth), Pair(0, 4, 9.0, truth),  // insane
      Pair(1, 4, 0.1, truth, 5),                                                  // too few
  };
  PairCalibration failed;
  failed.cam_a = 1;
  failed.cam_b = 3;
  failed.why = "RANSAC failed";
  pairs.push_back(failed);
  vsn::VisionGraphOptions opt;
  opt.min_common_frames = 20;
  opt.max_rms_px = 5.0;
  const VisionGraph g = vsn::BuildVisionGraph(5, pairs, opt);
  assert_true(g.HasEdge(0, 1) && g.HasEdge(1, 0));
  assert_false(g.HasEdge(0, 4));
  assert_false(g.HasEdge(1, 4));
  assert_false(g.HasEdge(1, 3));
  assert_false(g.HasEdge(0, 3));
  assert_true(g.WhyNoEdge(1, 3) == "RANSAC failed");
  assert_true(g.WhyNoEdge(4, 1).find("5 common frames") != std::string::npos);
  assert_true(g.WhyNoEdge(0, 4).find("RMS") != std::string::npos);
  assert_int_equal(g.common_frames(4, 1), 5);

  const auto sp = vsn::Dijkstra(g, 0);
  // 0-1-2 costs 0.6 < 0.7 direct.
  assert_int_equal(sp.parent[1], 0);
  assert_int_equal(sp.parent[2], 1);
  assert_int_equal(sp.parent[3], 2);
  assert_int_equal(sp.parent[4], 3);
  assert_int_equal(sp.parent[0], -1);
  assert_int_equal(sp.hops[4], 4);
  assert_true(std::abs(sp.distance[4] - 1.0) < 1e-12);

  const auto poses = vsn::ChainPoses(g, sp);
  for (int i = 0; i < 5; ++i) {
    assert_true(poses[i].has_value());
    const Rigid3d d = *poses[i] * truth[i].Inverse();
    assert_true(d.translation.norm() < 1e-9);
    assert_true(d.rotation.angularDistance(Eigen::Quaterniond::Identity()) < 1e-9);
  }
  assert_int_equal(static_cast<int>(vsn::ConnectedComponents(g).size()), 1);

  // Another reference: chaining gives cam_from_ref2.
  const auto sp3 = vsn::Dijkstra(g, 3);
  const auto poses3 = vsn::ChainPoses(g, sp3);
  for (int i = 0; i < 5; ++i) {
    const Rigid3d expect = truth[i] * truth[3].Inverse();
    const Rigid3d d = *poses3[i] * expect.Inverse();
    assert_true(d.translation.norm() < 1e-9);
  }
}

void test_ties_are_deterministic(void **) {
  std::vector<Rigid3d> truth(4);
  std::vector<PairCalibration> pairs = {Pair(0, 1, 0.5, truth), Pair(0, 2, 0.5, truth),
                                        Pair(1, 3, 0.5, truth), Pair(2, 3, 0.5, truth)};
  const VisionGraph g = vsn::BuildVisionGraph(4, pairs, vsn::VisionGraphOptions());
  for (int run = 0; run < 3; ++run) {
    const auto sp = vsn::Dijkstra(g, 0);
    assert_int_equal(sp.parent[3], 1);  // equal cost and hops: the lower index
  }
}

void test_components(void **) {
  std::vector<Rigid3d> truth(6);
  std::vector<PairCalibration> pairs = {Pair(0, 1, 0.5, truth), Pair(1, 2, 0.5, truth),
                                        Pair(3, 4, 0.5, truth)};
  const VisionGraph g = vsn::BuildVisionGraph(6, pairs, vsn::VisionGraphOptions());
  const auto comps = vsn::ConnectedComponents(g);
  assert_int_equal(static_cast<int>(comps.size()), 3);
  assert_string_equal(vsn::DescribeComponents(comps).c_str(), "{0, 1, 2}, {3, 4} and {5}");
  const auto sp = vsn::Dijkstra(g, 0);
  assert_false(sp.Reachable(3));
  assert_false(sp.Reachable(5));
  const auto poses = vsn::ChainPoses(g, sp);
  assert_true(poses[2].has_value());
  assert_false(poses[4].has_value());
  // Out-of-range and self pairs are ignored.
  std::vector<PairCalibration> bad = {Pair(0, 0, 0.1, truth)};
  bad[0].cam_b = 7;
  const VisionGraph g2 = vsn::BuildVisionGraph(6, bad, vsn::VisionGraphOptions());
  assert_int_equal(static_cast<int>(vsn::ConnectedComponents(g2).size()), 6);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_dijkstra_and_chaining),
      cmocka_unit_test(test_ties_are_deterministic),
      cmocka_unit_test(test_components),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
