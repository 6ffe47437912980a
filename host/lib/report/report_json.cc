#include "host/lib/report/report_json.h"

#include <cstdlib>
#include <cstring>

namespace vsn {
namespace report_internal {

namespace {

class JsonParser {
 public:
  explicit JsonParser(const std::string& s) : s_(s) {}
  bool Parse(Json* out) {
    if (!Value(out, 0)) return false;
    Ws();
    return i_ == s_.size();
  }

 private:
  void Ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\r' || s_[i_] == '\t'))
      ++i_;
  }
  bool Lit(const char* w) {
    const size_t n = std::strlen(w);
    if (s_.compare(i_, n, w) != 0) return false;
    i_ += n;
    return true;
  }
  bool Str(std::string* out) {
    if (i_ >= s_.size() || s_[i_] != '"') return false;
    ++i_;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        if (i_ >= s_.size()) return false;
        const char e = s_[i_++];
        switch (e) {
          case 'n':
            c = '\n';
            break;
          case 't':
            c = '\t';
            break;
          case 'r':
            c = '\r';
            break;
          case 'b':
            c = '\b';
            break;
          case 'f':
            c = '\f';
            break;
          case 'u':
            if (i_ + 4 > s_.size()) return false;
            i_ += 4;
            c = '?';  // not needed for numbers and keys
            break;
          default:
            c = e;
        }
      }
      out->push_back(c);
    }
    if (i_ >= s_.size()) return false;
    ++i_;
    return true;
  }
  bool Value(Json* v, int depth) {
    if (depth > 64) return false;
    Ws();
    if (i_ >= s_.size()) return false;
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      v->type = Json::kObject;
      Ws();
      if (i_ < s_.size() && s_[i_] == '}') return ++i_, true;
      while (true) {
        Ws();
        std::string key;
        if (!Str(&key)) return false;
        Ws();
        if (i_ >= s_.size() || s_[i_] != ':') return false;
        ++i_;
        Json val;
        if (!Value(&val, depth + 1)) return false;
        v->members.emplace_back(key, std::move(val));
        Ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == '}') return ++i_, true;
        return false;
      }
    }
    if (c == '[') {
      ++i_;
      v->type = Json::kArray;
      Ws();
      if (i_ < s_.size() && s_[i_] == ']') return ++i_, true;
      while (true) {
        Json val;
        if (!Value(&val, depth + 1)) return false;
        v->items.push_back(std::move(val));
        Ws();
        if (i_ < s_.size() && s_[i_] == ',') {
          ++i_;
          continue;
        }
        if (i_ < s_.size() && s_[i_] == ']') return ++i_, true;
        return false;
      }
    }
    if (c == '"') {
      v->type = Json::kString;
      return Str(&v->str);
    }
    if (Lit("true")) {
      v->type = Json::kBool;
      v->number = 1;
      return true;
    }
    if (Lit("false")) {
      v->type = Json::kBool;
      return true;
    }
    if (Lit("null")) return true;
    const char* start = s_.c_str() + i_;
    char* endp = nullptr;
    const double x = std::strtod(start, &endp);
    if (endp == start) return false;
    i_ += endp - start;
    v->type = Json::kNumber;
    v->number = x;
    return true;
  }
  const std::string& s_;
  size_t i_ = 0;
};

}  // namespace

bool ParseJson(const std::string& text, Json* out) {
  JsonParser parser(text);
  return parser.Parse(out);
}

// The sweep: the first array of objects whose elements have a numeric key
// naming the noise ("sigma", "noise", "sigma_px", ...).
const Json* FindSweep(const Json& j, std::string* sigma_key, int depth) {
  if (depth > 8) return nullptr;
  if (j.type == Json::kArray && !j.items.empty() && j.items[0].type == Json::kObject) {
    for (const auto& m : j.items[0].members) {
      if (m.second.type != Json::kNumber) continue;
      if (m.first.find("sigma") != std::string::npos ||
          m.first.find("noise") != std::string::npos) {
        *sigma_key = m.first;
        return &j;
      }
    }
  }
  for (const auto& it : j.items)
    if (const Json* r = FindSweep(it, sigma_key, depth + 1)) return r;
  for (const auto& m : j.members)
    if (const Json* r = FindSweep(m.second, sigma_key, depth + 1)) return r;
  return nullptr;
}

}  // namespace report_internal
}  // namespace vsn
