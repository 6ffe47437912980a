#include "host/lib/calib/coverage.h"

#include <algorithm>
#include <array>

namespace vsn {

int CoverageCell(const Camera& cam, const Eigen::Vector2d& uv, int grid_cols, int grid_rows) {
  const int gx = std::clamp(static_cast<int>((uv.x() + 0.5) / std::max(1, cam.width) * grid_cols),
                            0, grid_cols - 1);
  const int gy = std::clamp(static_cast<int>((uv.y() + 0.5) / std::max(1, cam.height) * grid_rows),
                            0, grid_rows - 1);
  return gy * grid_cols + gx;
}

std::vector<int> WandMarkersInView(const Camera& camera, const std::vector<Eigen::Vector2d>& uv,
                                   const WandSpec& wand, const WandIdOptions& options) {
  std::array<int, 3> w;
  if (!IdentifyWandInView(camera, uv, wand, options, &w)) return {};
  return std::vector<int>(w.begin(), w.begin() + (wand.markers == 3 ? 3 : 2));
}

double CoverageOf(const std::vector<int>& cells) {
  if (cells.empty()) return 0.0;
  const auto n = std::count_if(cells.begin(), cells.end(), [](int c) { return c > 0; });
  return static_cast<double>(n) / static_cast<double>(cells.size());
}

std::vector<std::vector<int>> WandCoverageCells(const Dataset& ds, int grid_cols, int grid_rows,
                                                const WandIdOptions& wand_id) {
  const int m = static_cast<int>(ds.cameras.size());
  std::vector<std::vector<int>> cells(m, std::vector<int>(grid_cols * grid_rows, 0));
  std::vector<Eigen::Vector2d> uv;
  ForEachCameraFrame(ds.blobs, [&](int64_t, int cam, size_t first, size_t last) {
    if (cam < 0 || cam >= m) return;
    uv.clear();
    for (size_t k = first; k < last; ++k) uv.push_back(ds.blobs[k].uv);
    for (int i : WandMarkersInView(ds.cameras[cam], uv, ds.wand, wand_id))
      if (i >= 0 && i < static_cast<int>(uv.size()))
        ++cells[cam][CoverageCell(ds.cameras[cam], uv[i], grid_cols, grid_rows)];
  });
  return cells;
}

std::vector<std::string> EmptyRegions(const std::vector<int>& cells, int grid_cols, int grid_rows) {
  static const char* kRegion[3][3] = {{"top-left", "top", "top-right"},
                                      {"left", "centre", "right"},
                                      {"bottom-left", "bottom", "bottom-right"}};
  std::vector<std::string> where;
  if (static_cast<int>(cells.size()) != grid_cols * grid_rows) return where;
  for (int ry = 0; ry < 3; ++ry)
    for (int rx = 0; rx < 3; ++rx) {
      int empty = 0, total = 0;
      for (int gy = 0; gy < grid_rows; ++gy)
        for (int gx = 0; gx < grid_cols; ++gx) {
          if (gy * 3 / grid_rows != ry || gx * 3 / grid_cols != rx) continue;
          ++total;
          empty += cells[gy * grid_cols + gx] == 0;
        }
      if (total > 0 && 2 * empty > total) where.push_back(kRegion[ry][rx]);
    }
  return where;
}

}  // namespace vsn
