// A minimal JSON reader for the report's bench file (the noise sweep of
// `make bench`). Internal to the report.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace vsn {
namespace report_internal {

struct Json {
  enum Type { kNull, kBool, kNumber, kString, kArray, kObject } type = kNull;
  double number = 0;
  std::string str;
  std::vector<Json> items;                            // array
  std::vector<std::pair<std::string, Json>> members;  // object, in file order
  const Json* Get(const std::string& key) const {
    for (const auto& m : members)
      if (m.first == key) return &m.second;
    return nullptr;
  }
};

// Parses the whole of text (nesting up to 64 deep; \u escapes become '?').
// False on any syntax error or trailing text.
bool ParseJson(const std::string& text, Json* out);

// The sweep: the first array of objects whose elements have a numeric key
// naming the noise ("sigma", "noise", "sigma_px", ...); *sigma_key is that key.
// nullptr when there is none (searched 8 levels deep).
const Json* FindSweep(const Json& j, std::string* sigma_key, int depth = 0);

}  // namespace report_internal
}  // namespace vsn
