#include "host/lib/util/path_util.h"

#include <algorithm>
#include <filesystem>
#include <system_error>

namespace vsn {
namespace {

std::filesystem::path Resolved(const std::string& p) {
  std::error_code ec;
  std::filesystem::path r = std::filesystem::weakly_canonical(std::filesystem::absolute(p, ec), ec);
  if (ec) r = std::filesystem::absolute(p, ec).lexically_normal();
  // "dir/" and "dir" are the same folder.
  if (!r.has_filename() && r.has_parent_path()) r = r.parent_path();
  return r;
}

}  // namespace

bool SamePath(const std::string& a, const std::string& b) {
  return !a.empty() && !b.empty() && Resolved(a) == Resolved(b);
}

bool PathInside(const std::string& path, const std::string& dir) {
  if (path.empty() || dir.empty()) return false;
  const auto p = Resolved(path), d = Resolved(dir);
  auto pi = p.begin();
  for (auto di = d.begin(); di != d.end(); ++di, ++pi)
    if (pi == p.end() || *pi != *di) return false;
  return true;
}

std::string InputNamedBy(const std::string& output, const std::vector<std::string>& inputs) {
  for (const auto& in : inputs)
    if (!in.empty() && PathInside(output, in)) return in;
  return "";
}

std::vector<std::string> ListFolder(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    names.push_back(it->path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string JoinNames(const std::vector<std::string>& names, size_t max) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < max; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > max) s += ", ...";
  return s;
}

}  // namespace vsn
