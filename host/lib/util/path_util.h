// Paths as the commands compare them: whether two paths name the same file
// or folder (existing or not: "a/./b", "a/b/" and a symbolic link to it are
// the same), whether one lies inside a folder, and a folder's entries. For the
// checks "an output is not one of the inputs" and "a reused output folder".
#pragma once

#include <string>
#include <vector>

namespace vsn {

// True when a and b name the same path once made absolute and resolved
// (symbolic links of the existing part followed).
bool SamePath(const std::string& a, const std::string& b);

// True when path is dir itself or lies below it (same resolution as SamePath).
bool PathInside(const std::string& path, const std::string& dir);

// The first of `inputs` (files or folders) that `output` is or lies inside;
// "" when none (empty inputs are skipped).
std::string InputNamedBy(const std::string& output, const std::vector<std::string>& inputs);

// The entries of a folder (names, without "." and ".."), sorted; empty when
// it does not exist or cannot be read.
std::vector<std::string> ListFolder(const std::string& dir);

// "a, b, c" of at most `max` names, then ", ..." .
std::string JoinNames(const std::vector<std::string>& names, size_t max = 6);

}  // namespace vsn
