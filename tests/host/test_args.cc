// host/lib/util/args.h, the one argument parser: `--name value` and
// `--name=value` alike, positional arguments anywhere, `--` ends the options,
// numbers strict (whole text, in range, finite), and every usage error makes
// the parse stop with failed() or a false return.
#include <string>
#include <vector>

#include "host/lib/util/args.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

// argv for ArgParser from a list (argv[0] = "prog").
struct Argv {
  explicit Argv(std::vector<std::string> a) : args(std::move(a)) {
    args.insert(args.begin(), "prog");
    for (auto& s : args) ptrs.push_back(&s[0]);
    ptrs.push_back(nullptr);
  }
  int argc() const { return static_cast<int>(args.size()); }
  char** argv() { return ptrs.data(); }
  std::vector<std::string> args;
  std::vector<char*> ptrs;
};

void test_forms(void** /*state*/) {
  Argv a({"in1", "--out", "o.yaml", "--threads=3", "-q", "--", "--not-an-option", "-"});
  vsn::ArgParser p("prog", a.argc(), a.argv());
  std::vector<std::string> positional;
  std::string out;
  int threads = 0;
  bool quiet = false;
  while (p.Next()) {
    if (p.Is("-o", "--out")) {
      assert_true(p.Value(&out));
    } else if (p.Is("--threads")) {
      assert_true(p.Int(&threads, 1, 64));
    } else if (p.Is("-q", "--quiet")) {
      quiet = true;
    } else {
      assert_true(p.Positional());
      positional.push_back(p.arg());
    }
  }
  assert_false(p.failed());
  assert_string_equal(out.c_str(), "o.yaml");
  assert_int_equal(threads, 3);
  assert_true(quiet);
  assert_int_equal(positional.size(), 3);
  assert_string_equal(positional[0].c_str(), "in1");
  assert_string_equal(positional[1].c_str(), "--not-an-option");
  assert_string_equal(positional[2].c_str(), "-");
}

// One option with one value through Int / Double: did it parse?
bool IntOf(const std::string& text, long long lo, long long hi, long long* v) {
  Argv a({"--n", text});
  vsn::ArgParser p("prog", a.argc(), a.argv());
  assert_true(p.Next());
  return p.Int(v, lo, hi);
}

bool DoubleOf(const std::string& text, double lo, double hi, double* v) {
  Argv a({"--x=" + text});
  vsn::ArgParser p("prog", a.argc(), a.argv());
  assert_true(p.Next());
  return p.Double(v, lo, hi);
}

void test_strict_numbers(void** /*state*/) {
  long long n = -7;
  assert_true(IntOf("12", 0, 100, &n));
  assert_int_equal(n, 12);
  assert_true(IntOf("-1", -1, 100, &n));
  assert_int_equal(n, -1);
  for (const char* bad : {"x", "", "2x", "1.5", " 3", "3 ", "99999999999999999999"}) {
    n = -7;
    assert_false(IntOf(bad, -1000, 1000, &n));
    assert_int_equal(n, -7);  // untouched
  }
  assert_false(IntOf("0", 1, 1024, &n));     // below the range
  assert_false(IntOf("1025", 1, 1024, &n));  // above it
  double x = -7;
  assert_true(DoubleOf("0.25", 0, 1, &x));
  assert_true(x == 0.25);
  for (const char* bad : {"abc", "", "1e999", "nan", "inf", "0.5m", " 1"}) {
    x = -7;
    assert_false(DoubleOf(bad, -vsn::ArgParser::kInf, vsn::ArgParser::kInf, &x));
    assert_true(x == -7);
  }
  assert_false(DoubleOf("0", vsn::ArgParser::kAboveZero, vsn::ArgParser::kInf, &x));  // "> 0"
  assert_true(DoubleOf("1e-300", vsn::ArgParser::kAboveZero, vsn::ArgParser::kInf, &x));
}

void test_usage_errors(void** /*state*/) {
  {  // a missing value
    Argv a({"--out"});
    vsn::ArgParser p("prog", a.argc(), a.argv());
    assert_true(p.Next());
    std::string v = "kept";
    assert_false(p.Value(&v));
    assert_string_equal(v.c_str(), "kept");
  }
  {  // a flag given a value stops the walk
    Argv a({"--quiet=yes", "next"});
    vsn::ArgParser p("prog", a.argc(), a.argv());
    assert_true(p.Next());
    assert_true(p.Is("--quiet"));
    assert_false(p.Next());
    assert_true(p.failed());
  }
  {  // unknown options and arguments
    Argv a({"--foo"});
    vsn::ArgParser p("prog", a.argc(), a.argv());
    assert_true(p.Next());
    assert_false(p.Positional());
    assert_int_equal(p.Unknown(), vsn::kExitUsage);
    assert_int_equal(p.Usage("anything"), 2);
  }
  {  // an optional value: taken after '=' or when accepted
    Argv a({"--mode", "focal", "--mode", "file.txt", "--mode=x"});
    vsn::ArgParser p("prog", a.argc(), a.argv());
    auto accept = [](const std::string& s) { return s == "focal"; };
    std::string m;
    assert_true(p.Next());
    assert_true(p.OptionalValue(&m, accept));
    assert_string_equal(m.c_str(), "focal");
    assert_true(p.Next());
    m.clear();
    assert_false(p.OptionalValue(&m, accept));  // file.txt stays positional
    assert_true(p.Next());
    assert_true(p.Positional());
    assert_true(p.Next());
    assert_true(p.OptionalValue(&m, accept));
    assert_string_equal(m.c_str(), "x");
    assert_false(p.Next());
    assert_false(p.failed());
  }
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_forms),
      cmocka_unit_test(test_strict_numbers),
      cmocka_unit_test(test_usage_errors),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
