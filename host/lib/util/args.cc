#include "host/lib/util/args.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace vsn {

bool ParseInt64(const std::string& s, long long* v) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return false;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(s.c_str(), &end, 10);
  if (errno || *end) return false;
  *v = x;
  return true;
}

bool ParseFiniteDouble(const std::string& s, double* v) {
  if (s.empty() || std::isspace(static_cast<unsigned char>(s[0]))) return false;
  char* end = nullptr;
  errno = 0;
  const double x = std::strtod(s.c_str(), &end);
  if (errno || *end || !std::isfinite(x)) return false;
  *v = x;
  return true;
}

ArgParser::ArgParser(std::string prog, int argc, char** argv, int first)
    : prog_(std::move(prog)), argc_(argc), argv_(argv), i_(first - 1) {}

bool ArgParser::Next() {
  if (failed_) return false;
  if (has_inline_ && !inline_used_) {
    Usage(name_ + " takes no value ('" + name_ + "=" + inline_value_ + "')");
    failed_ = true;
    return false;
  }
  if (++i_ >= argc_) return false;
  const std::string a = argv_[i_];
  has_inline_ = inline_used_ = false;
  inline_value_.clear();
  if (!options_ended_ && a == "--") {
    options_ended_ = true;
    return Next();
  }
  positional_ = options_ended_ || a.size() < 2 || a[0] != '-';
  name_ = a;
  const size_t eq = a.find('=');
  if (!positional_ && a.rfind("--", 0) == 0 && eq != std::string::npos) {
    name_ = a.substr(0, eq);
    inline_value_ = a.substr(eq + 1);
    has_inline_ = true;
  }
  return true;
}

bool ArgParser::Is(const char* name, const char* alias) const {
  if (positional_) return false;
  return name_ == name || (alias && name_ == alias);
}

bool ArgParser::Raw(std::string* v, const char* need) {
  if (has_inline_) {
    inline_used_ = true;
    *v = inline_value_;
    return true;
  }
  if (i_ + 1 >= argc_) {
    Usage(name_ + " needs " + (need ? need : "a value"));
    return false;
  }
  *v = argv_[++i_];
  return true;
}

bool ArgParser::Value(std::string* v, const char* need) {
  std::string s;
  if (!Raw(&s, need)) return false;
  *v = s;
  return true;
}

bool ArgParser::Int(long long* v, long long lo, long long hi, const char* need) {
  std::string s;
  if (!Raw(&s, need)) return false;
  long long x = 0;
  if (!ParseInt64(s, &x)) {
    Usage(name_ + ": '" + s + "' is not an integer");
    return false;
  }
  if (x < lo || x > hi) {
    Usage(need ? name_ + " needs " + need
               : name_ + ": " + s + " is not in " + std::to_string(lo) + ".." + std::to_string(hi));
    return false;
  }
  *v = x;
  return true;
}

bool ArgParser::Int(int* v, long long lo, long long hi, const char* need) {
  long long x = 0;
  if (!Int(&x, lo, hi, need)) return false;
  *v = static_cast<int>(x);
  return true;
}

bool ArgParser::Double(double* v, double lo, double hi, const char* need) {
  std::string s;
  if (!Raw(&s, need)) return false;
  double x = 0;
  if (!ParseFiniteDouble(s, &x)) {
    Usage(name_ + ": '" + s + "' is not a number");
    return false;
  }
  if (!(x >= lo && x <= hi)) {
    char range[96];
    if (lo == kAboveZero)
      std::snprintf(range, sizeof range, "> 0");
    else if (hi == kInf)
      std::snprintf(range, sizeof range, ">= %g", lo);
    else
      std::snprintf(range, sizeof range, "%g..%g", lo, hi);
    Usage(need ? name_ + " needs " + need : name_ + ": " + s + " is not " + range);
    return false;
  }
  *v = x;
  return true;
}

bool ArgParser::OptionalValue(std::string* v, bool (*accept)(const std::string&)) {
  if (has_inline_) {
    inline_used_ = true;
    *v = inline_value_;
    return true;
  }
  if (i_ + 1 < argc_ && accept(argv_[i_ + 1])) {
    *v = argv_[++i_];
    return true;
  }
  return false;
}

int ArgParser::Usage(const std::string& msg) const {
  std::fprintf(stderr, "%s: %s (see --help)\n", prog_.c_str(), msg.c_str());
  return kExitUsage;
}

int ArgParser::Unknown() const {
  return Usage(positional_ ? "unexpected argument '" + name_ + "'" : "unknown option " + name_);
}

}  // namespace vsn
