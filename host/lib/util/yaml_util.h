// Reading OpenCV FileStorage text (YAML or JSON) defensively: the one place a
// file or string is opened with cv::FileStorage for reading, and the helpers
// that read its nodes. cv::FileNode >> cv::Mat trusts `rows` and `cols` (a
// corrupt file asks for gigabytes) and throws on type mismatches; the matrix
// helper checks the node's shape first.
#pragma once

#include <exception>
#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace vsn {

// The largest YAML or JSON file read (far above any calibration, camera or
// scene file this project writes).
constexpr long long kMaxStorageFileBytes = 64LL << 20;

// Reads `path`, a regular file of at most kMaxStorageFileBytes, into *text.
// False with "PATH: reason" when it is missing, not regular or larger.
bool ReadStorageFile(const std::string& path, std::string* text, std::string* error);

// ReadStorageFile, then OpenStorageText. False with a one-line error naming
// the file.
bool OpenStorageFile(const std::string& path, cv::FileStorage* fs, std::string* error);

// Opens `text` for reading from memory: OpenCV YAML (first line "%YAML:1.x")
// or JSON (first character '{'); anything else (XML included) is refused.
// YAML text passes CheckYamlText before OpenCV sees it. False with a one-line
// error "NAME: why" or, for a parse error, "NAME:LINE: why".
bool OpenStorageText(const std::string& text, const std::string& name, cv::FileStorage* fs,
                     std::string* error);

// OpenCV 4.6's YAML reader (YAMLParser::parse) loops forever when, after a
// first document has ended before the end of the text, the next item starts
// with '-' but not "---" (it neither advances nor fails). A first document
// ends early only when its top-level collection does not start in column 0 of
// its own line (content on the "---" line, an indented, flow-style or tagged
// top level) or at a line starting "...". This check refuses those two shapes
// (and NUL bytes), which no writer of this project produces; what it passes
// is read to the end as one document. False with the 1-based line and why.
bool CheckYamlText(const std::string& text, int* line, std::string* why);

// One line for an exception thrown while opening or reading a FileStorage:
// "NAME:LINE: message" for an OpenCV parse error, "NAME: message" otherwise.
std::string StorageError(const std::exception& e, const std::string& name);

// An Eigen matrix as a cv::Mat (CV_64F, CV_32S) to write with FileStorage.
cv::Mat ToCvMat(const Eigen::MatrixXd& m);
cv::Mat ToCvMatInt(const Eigen::MatrixXi& m);

// Reads an `!!opencv-matrix` node of at most max_rows x max_cols into a
// CV_64F matrix. False (with a reason) when the node is missing, not a
// matrix, too large, its data count does not match, or a value is not finite.
bool ReadSmallMatrix(const cv::FileNode& node, int max_rows, int max_cols, cv::Mat* out,
                     std::string* why);

// Reads a number (int or real) node; false when missing or not a number.
bool ReadNumber(const cv::FileNode& node, double* value);

}  // namespace vsn
