// The wand's coverage of each camera's image: a grid of cells counting the
// markers of the whole wand identified in its blobs. One home for capture's
// live progress (capture.h), the verdict's coverage check (verdict.h) and the
// report's coverage images.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "host/lib/calib/wand_id.h"
#include "host/lib/camera/camera.h"
#include "host/lib/dataset/dataset.h"

namespace vsn {

// The grid (columns x rows per image) and the fraction of its cells a camera
// needs covered: capture's defaults, the verdict's and the report's grid.
constexpr int kCoverageGridCols = 8;
constexpr int kCoverageGridRows = 6;
// Walls and the floor can hide much of an image: in paper8, camera 2 (the
// paper's Cam3) reaches 31 %.
constexpr double kMinCoverage = 0.3;

// The cell (row-major, grid_cols x grid_rows) of the coverage grid that pixel
// uv falls in: the grid of capture's progress and of the report.
int CoverageCell(const Camera& camera, const Eigen::Vector2d& uv, int grid_cols, int grid_rows);
// The blobs (indices into uv) of the whole wand identified in one camera's
// blobs of one frame, empty when it is not: what the coverage counts (spurious
// blobs do not count).
std::vector<int> WandMarkersInView(const Camera& camera, const std::vector<Eigen::Vector2d>& uv,
                                   const WandSpec& wand, const WandIdOptions& options);

// Per camera of the dataset its coverage grid (grid_rows x grid_cols,
// row-major): the markers of the whole wand identified in its blobs of each
// frame per cell, as capture's progress counts them.
std::vector<std::vector<int>> WandCoverageCells(const Dataset& dataset, int grid_cols,
                                                int grid_rows, const WandIdOptions& wand_id);
// The fraction of a grid's cells with at least one marker.
double CoverageOf(const std::vector<int>& cells);
// The 3x3 regions of the image ("top-left", "top", ..., "bottom-right") with
// most of their grid cells empty: where to wave.
std::vector<std::string> EmptyRegions(const std::vector<int>& cells, int grid_cols, int grid_rows);

}  // namespace vsn
