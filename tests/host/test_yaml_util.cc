// host/lib/yaml_util: the one way YAML/JSON text reaches cv::FileStorage.
// CheckYamlText refuses every shape on which OpenCV 4.6's YAML reader loops
// forever (each input below hangs a bare cv::FileStorage: see the two files
// in tests/fuzz/regressions/calibration/), and passes what OpenCV's writer
// produces; OpenStorageText opens YAML and JSON, refuses XML and headerless
// text, and turns parse errors into one line "NAME:LINE: message";
// ReadStorageFile refuses missing, special and oversized files.
#include <cstdio>
#include <cstdlib>
#include <string>

#include <unistd.h>

#include <opencv2/core.hpp>

#include "host/lib/util/yaml_util.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

struct HangCase {
  const char* text;
  int line;  // the line CheckYamlText names
};

// Each hangs cv::FileStorage in OpenCV 4.6 (checked by hand with a bare
// reader under alarm(2)): a first document that ends before the text does,
// then a line whose item starts with '-' but not "---", not the last line.
const HangCase kHangs[] = {
    {"%YAML:1.0\n---s: 0\nre--s: 0\nremeras: 2\nreferenc]\n", 2},  // the fuzzer's find
    {"%YAML:1.0\n---s: 0\nre--s: 0\nab: 1\n", 2},                  // keys on the --- line
    {"%YAML:1.0\n   s: 0\nre--s: 0\nab: 1\n", 2},                  // an indented top level
    {"%YAML:1.0\n---\na: 1\n...\n-x\n", 5},                        // after an end marker
    {"%YAML:1.0\n---\na: 1\n...\n-x: 1\nab: 2\n", 5},
    {"%YAML:1.0\n---\na: 1\n... -x\nab: 2\n", 4},  // on the marker's line
};

void test_hang_shapes_refused(void**) {
  for (const HangCase& h : kHangs) {
    int line = 0;
    std::string why;
    assert_false(vsn::CheckYamlText(h.text, &line, &why));
    assert_int_equal(line, h.line);
    assert_false(why.empty());
    cv::FileStorage fs;
    std::string error;
    assert_false(vsn::OpenStorageText(h.text, "c.yaml", &fs, &error));
    const std::string prefix = "c.yaml:" + std::to_string(h.line) + ": ";
    assert_true(error.rfind(prefix, 0) == 0);
    assert_true(error.find('\n') == std::string::npos);
  }
  // The other shapes that can end a first document early: flow and tagged
  // top levels, a NUL byte.
  for (const char* t : {"%YAML:1.0\n{a: 1}\n-x\nb: 1\n", "%YAML:1.0\n[1]\n-x\nb: 1\n",
                        "%YAML:1.0\n---\n!!map\n  a: 1\nb---c\nd: 1\n"})
    assert_false(vsn::CheckYamlText(t, nullptr, nullptr));
  const std::string nul("%YAML:1.0\na: 1\nb: \0\n", 20);
  int line = 0;
  assert_false(vsn::CheckYamlText(nul, &line, nullptr));
  assert_int_equal(line, 3);
}

// What OpenCV's writer makes (our writers use it) passes and reads back.
void test_written_yaml_and_json_open(void**) {
  for (int format : {cv::FileStorage::FORMAT_YAML, cv::FileStorage::FORMAT_JSON}) {
    cv::FileStorage w(".txt", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | format);
    w << "num_cameras" << 2 << "name"
      << "a - b --- c ... d";
    w << "cam0"
      << "{"
      << "R" << cv::Mat::eye(3, 3, CV_64F) << "list"
      << "[" << 1 << -2 << "]"
      << "}";
    if (format == cv::FileStorage::FORMAT_YAML) w.writeComment("--- and ... in a comment");
    w << "seq"
      << "["
      << "{"
      << "x" << -1.5 << "}"
      << "]";
    const std::string text = w.releaseAndGetString();
    if (format == cv::FileStorage::FORMAT_YAML) {
      int line = -1;
      std::string why;
      assert_true(vsn::CheckYamlText(text, &line, &why));
    }
    cv::FileStorage fs;
    std::string error;
    assert_true(vsn::OpenStorageText(text, "x", &fs, &error));
    assert_int_equal(static_cast<int>(fs["num_cameras"]), 2);
    cv::Mat R;
    assert_true(vsn::ReadSmallMatrix(fs["cam0"]["R"], 3, 3, &R, &error));
    assert_true(R.at<double>(2, 2) == 1.0);
    assert_true(static_cast<double>(fs["seq"][0]["x"]) == -1.5);
  }
  // Blank lines, comments, a BOM and "..." at the very end are fine too.
  assert_true(vsn::CheckYamlText("\xEF\xBB\xBF%YAML:1.0\n# c\n\n---  # c\na: 1\n...\n# end\n\n",
                                 nullptr, nullptr));
}

void test_other_formats_and_errors(void**) {
  cv::FileStorage fs;
  std::string error;
  assert_false(vsn::OpenStorageText("", "e.yaml", &fs, &error));
  assert_string_equal(error.c_str(), "e.yaml: empty file");
  assert_false(vsn::OpenStorageText("a: 1\n", "h.yaml", &fs, &error));  // no %YAML line
  assert_true(error.rfind("h.yaml: not OpenCV YAML", 0) == 0);
  assert_false(
      vsn::OpenStorageText("<?xml version=\"1.0\"?>\n<opencv_storage><a>1</a>"
                           "</opencv_storage>\n",
                           "x.xml", &fs, &error));
  assert_true(error.rfind("x.xml: not OpenCV YAML", 0) == 0);
  // OpenCV's parse error: one line with the file and the line.
  assert_false(vsn::OpenStorageText("%YAML:1.0\na: 1\nb c\n", "p.yaml", &fs, &error));
  assert_true(error.rfind("p.yaml:3: ", 0) == 0);
  assert_true(error.find('\n') == std::string::npos && error.size() > 10);
  assert_false(vsn::OpenStorageText("{\"a\": 1,\n\"b\" 2}", "p.json", &fs, &error));
  assert_true(error.rfind("p.json:2: ", 0) == 0);
  assert_true(error.find('\n') == std::string::npos);
}

void test_read_storage_file(void**) {
  std::string text, error;
  assert_false(vsn::ReadStorageFile("/nonexistent/c.yaml", &text, &error));
  assert_string_equal(error.c_str(), "/nonexistent/c.yaml: no such file");
  assert_false(vsn::ReadStorageFile("/dev/zero", &text, &error));
  assert_true(error.find("not a regular file") != std::string::npos);
  char path[] = "/tmp/vsn_yaml_XXXXXX";
  const int fd = mkstemp(path);
  assert_true(fd >= 0);
  // Sparse: one byte past the bound costs no disk.
  assert_int_equal(ftruncate(fd, vsn::kMaxStorageFileBytes + 1), 0);
  close(fd);
  assert_false(vsn::ReadStorageFile(path, &text, &error));
  assert_true(error.find("larger than 64 MiB") != std::string::npos);
  cv::FileStorage fs;
  assert_false(vsn::OpenStorageFile(path, &fs, &error));
  assert_true(error.rfind(path, 0) == 0);
  std::remove(path);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_hang_shapes_refused),
      cmocka_unit_test(test_written_yaml_and_json_open),
      cmocka_unit_test(test_other_formats_and_errors),
      cmocka_unit_test(test_read_storage_file),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
