// Atomic writes under faults: a full disk (RLIMIT_FSIZE makes write(2) fail
// with EFBIG, as ENOSPC would), an unwritable folder, a missing folder. The
// old file must stay intact, nothing partial or temporary may be left, and
// the error must name the path.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <dirent.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "host/lib/util/io_util.h"
#include "tests/cmocka_cxx.h"  // last

namespace {

std::string MakeTempDir() {
  char tmpl[] = "/tmp/vsn_io_XXXXXX";
  assert_non_null(mkdtemp(tmpl));
  return tmpl;
}

int CountEntries(const std::string& dir) {
  DIR* d = opendir(dir.c_str());
  assert_non_null(d);
  int n = 0;
  while (const dirent* e = readdir(d)) {
    if (std::strcmp(e->d_name, ".") && std::strcmp(e->d_name, "..")) ++n;
  }
  closedir(d);
  return n;
}

void RemoveDir(const std::string& dir) {
  const std::string cmd = "rm -rf '" + dir + "'";
  assert_int_equal(std::system(cmd.c_str()), 0);
}

void test_write_and_replace(void**) {
  const std::string dir = MakeTempDir();
  std::string err, back;
  assert_true(vsn::AtomicWriteFile(dir + "/a.yaml", "first\n", &err));
  assert_true(vsn::AtomicWriteFile(dir + "/a.yaml", "second\n", &err));
  assert_true(vsn::ReadWholeFile(dir + "/a.yaml", &back, &err));
  assert_string_equal(back.c_str(), "second\n");
  assert_int_equal(CountEntries(dir), 1);
  RemoveDir(dir);
}

void test_full_disk_leaves_old_file(void**) {
  const std::string dir = MakeTempDir();
  std::string err, back;
  assert_true(vsn::AtomicWriteFile(dir + "/calibration.yaml", "old\n", &err));
  // A file-size limit makes write(2) fail part-way, like a full disk.
  std::signal(SIGXFSZ, SIG_IGN);
  rlimit old_limit;
  getrlimit(RLIMIT_FSIZE, &old_limit);
  rlimit small = old_limit;
  small.rlim_cur = 4096;
  assert_int_equal(setrlimit(RLIMIT_FSIZE, &small), 0);
  const bool ok = vsn::AtomicWriteFile(dir + "/calibration.yaml", std::string(1 << 20, 'x'), &err);
  setrlimit(RLIMIT_FSIZE, &old_limit);
  assert_false(ok);
  std::printf("  full disk: %s\n", err.c_str());
  assert_non_null(std::strstr(err.c_str(), "calibration.yaml"));
  assert_true(vsn::ReadWholeFile(dir + "/calibration.yaml", &back, &err));
  assert_string_equal(back.c_str(), "old\n");
  assert_int_equal(CountEntries(dir), 1);  // no temporary left behind
  RemoveDir(dir);
}

void test_unwritable_and_missing_folder(void**) {
  std::string err;
  assert_false(vsn::AtomicWriteFile("/nonexistent_vsn_dir/calibration.yaml", "x", &err));
  assert_non_null(std::strstr(err.c_str(), "/nonexistent_vsn_dir/calibration.yaml"));
  const std::string dir = MakeTempDir();
  assert_int_equal(chmod(dir.c_str(), 0555), 0);
  // root ignores permission bits; drop to nobody's uid only where we can.
  const bool root = geteuid() == 0;
  if (!root) {
    assert_false(vsn::AtomicWriteFile(dir + "/c.yaml", "x", &err));
    assert_int_equal(CountEntries(dir), 0);
  }
  chmod(dir.c_str(), 0755);
  // a path whose parent is a regular file fails for root too
  assert_true(vsn::AtomicWriteFile(dir + "/file", "x", &err));
  assert_false(vsn::AtomicWriteFile(dir + "/file/c.yaml", "x", &err));
  assert_non_null(std::strstr(err.c_str(), "file/c.yaml"));
  assert_int_equal(CountEntries(dir), 1);
  RemoveDir(dir);
}

void test_make_dirs(void**) {
  const std::string dir = MakeTempDir();
  std::string err;
  assert_true(vsn::MakeDirs(dir + "/a/b/c", &err));
  assert_true(vsn::FileExists(dir + "/a/b/c"));
  assert_true(vsn::AtomicWriteFile(dir + "/f", "x", &err));
  assert_false(vsn::MakeDirs(dir + "/f/g", &err));
  RemoveDir(dir);
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_write_and_replace),
      cmocka_unit_test(test_full_disk_leaves_old_file),
      cmocka_unit_test(test_unwritable_and_missing_folder),
      cmocka_unit_test(test_make_dirs),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
