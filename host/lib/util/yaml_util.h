// Reading OpenCV FileStorage nodes defensively. cv::FileNode >> cv::Mat
// trusts `rows` and `cols` (a corrupt file asks for gigabytes) and throws on
// type mismatches; these helpers check the node's shape first.
#pragma once

#include <string>

#include <opencv2/core.hpp>

namespace vsn {

// Reads an `!!opencv-matrix` node of at most max_rows x max_cols into a
// CV_64F matrix. False (with a reason) when the node is missing, not a
// matrix, too large, its data count does not match, or a value is not finite.
bool ReadSmallMatrix(const cv::FileNode& node, int max_rows, int max_cols, cv::Mat* out,
                     std::string* why);

// Reads a number (int or real) node; false when missing or not a number.
bool ReadNumber(const cv::FileNode& node, double* value);

}  // namespace vsn
