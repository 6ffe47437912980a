#include "host/lib/util/io_util.h"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace vsn {

namespace {

std::string Reason(const std::string& path, const char* what, int e) {
  return path + ": " + what + ": " + std::strerror(e);
}

mode_t FileMode() {
  // 0666 minus the umask, as open(2) would have made it (mkstemp makes 0600).
  static const mode_t mode = [] {
    const mode_t mask = umask(022);
    umask(mask);
    return static_cast<mode_t>(0666 & ~mask);
  }();
  return mode;
}

}  // namespace

std::string AtomicTempTemplate(const std::string& path) {
  const size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "" : path.substr(0, slash + 1);
  const std::string name = slash == std::string::npos ? path : path.substr(slash + 1);
  return dir + "." + name + ".XXXXXX.partial";
}

AtomicFile::~AtomicFile() {
  Discard();
}

bool AtomicFile::Open(const std::string& path, std::string* error) {
  Discard();
  path_ = path;
  closed_ = false;
  const size_t slash = path.rfind('/');
  if (path.empty() || slash + 1 == path.size()) {
    if (error) *error = path + ": not a file name";
    return false;
  }
  std::string tmpl = AtomicTempTemplate(path);
  // mkstemps: O_CREAT|O_EXCL|O_RDWR, mode 0600, a fresh name; never follows a
  // symlink planted at the name.
  const int fd = mkostemps(tmpl.data(), 8, O_CLOEXEC);
  if (fd < 0) {
    if (error) *error = Reason(path, "cannot create a temporary file", errno);
    return false;
  }
  f_ = fdopen(fd, "wb");
  if (!f_) {
    const int e = errno;
    close(fd);
    unlink(tmpl.c_str());
    if (error) *error = Reason(path, "cannot create a temporary file", e);
    return false;
  }
  tmp_ = tmpl;
  return true;
}

bool AtomicFile::Close(std::string* error) {
  if (closed_) return true;
  if (!f_) {
    if (error) *error = path_ + ": not open";
    return false;
  }
  int e = 0;
  if (std::fflush(f_) != 0 || std::ferror(f_)) e = errno ? errno : EIO;
  if (e == 0 && fsync(fileno(f_)) != 0) e = errno;
  if (e == 0 && fchmod(fileno(f_), FileMode()) != 0) e = errno;
  if (std::fclose(f_) != 0 && e == 0) e = errno;
  f_ = nullptr;
  if (e != 0) {
    unlink(tmp_.c_str());
    tmp_.clear();
    if (error) *error = Reason(path_, "write failed", e);
    return false;
  }
  closed_ = true;
  return true;
}

bool AtomicFile::Publish(std::string* error) {
  if (!closed_) {
    if (error && error->empty()) *error = path_ + ": not written";
    return false;
  }
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int e = errno;
    unlink(tmp_.c_str());
    tmp_.clear();
    closed_ = false;
    if (error) *error = Reason(path_, "cannot rename into place", e);
    return false;
  }
  tmp_.clear();
  closed_ = false;
  return true;
}

bool AtomicFile::Commit(std::string* error) {
  return Close(error) && Publish(error);
}

void AtomicFile::Discard() {
  if (f_) {
    std::fclose(f_);
    f_ = nullptr;
  }
  if (!tmp_.empty()) unlink(tmp_.c_str());
  tmp_.clear();
  closed_ = false;
}

bool AtomicWriteFile(const std::string& path, const std::string& contents, std::string* error) {
  auto out = std::make_unique<AtomicFile>();
  if (!out->Open(path, error)) return false;
  if (!contents.empty() &&
      std::fwrite(contents.data(), 1, contents.size(), out->file()) != contents.size()) {
    const int e = errno ? errno : EIO;
    out->Discard();
    if (error) *error = Reason(path, "write failed", e);
    return false;
  }
  if (!out->Close(error)) return false;
  if (DeferredRenames* scope = DeferredRenames::Current()) {
    scope->Stage(std::move(out));
    return true;
  }
  return out->Publish(error);
}

namespace {
thread_local DeferredRenames* g_rename_scope = nullptr;
}  // namespace

DeferredRenames::DeferredRenames() : outer_(g_rename_scope) {
  g_rename_scope = this;
}

DeferredRenames::~DeferredRenames() {
  g_rename_scope = outer_;
  // Unpublished temporaries are removed by ~AtomicFile.
}

DeferredRenames* DeferredRenames::Current() {
  return g_rename_scope;
}

void DeferredRenames::Stage(std::unique_ptr<AtomicFile> file) {
  // A nested scope hands its files to the outermost one.
  DeferredRenames* s = this;
  while (s->outer_) s = s->outer_;
  s->staged_.push_back(std::move(file));
}

bool DeferredRenames::Publish(std::string* error) {
  if (outer_) return true;  // nested: the outer scope renames
  bool ok = true;
  for (auto& f : staged_)
    if (ok && !f->Publish(error)) ok = false;
  staged_.clear();  // the rest (after a failure) is removed
  return ok;
}

bool ReadWholeFile(const std::string& path, std::string* contents, std::string* error) {
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (error) *error = Reason(path, "cannot open", errno);
    return false;
  }
  // Regular files of bounded size only: /dev/zero or a FIFO in a dataset
  // would be read forever.
  struct stat st = {};
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode) || st.st_size > kMaxReadFileBytes) {
    close(fd);
    if (error)
      *error = path + (S_ISREG(st.st_mode)
                           ? ": larger than " + std::to_string(kMaxReadFileBytes >> 20) + " MiB"
                           : ": not a regular file");
    return false;
  }
  std::string text;
  text.resize(static_cast<size_t>(st.st_size));
  size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = read(fd, &text[got], text.size() - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int e = errno;
      close(fd);
      if (error) *error = Reason(path, "read error", e);
      return false;
    }
    if (n == 0) break;  // shrank meanwhile
    got += static_cast<size_t>(n);
  }
  close(fd);
  text.resize(got);
  *contents = std::move(text);
  return true;
}

bool MakeDirs(const std::string& path, std::string* error) {
  if (path.empty()) return true;
  std::string cur;
  size_t pos = 0;
  while (pos != std::string::npos) {
    pos = path.find('/', pos + 1);
    cur = path.substr(0, pos);
    if (cur.empty()) continue;
    if (mkdir(cur.c_str(), 0755) != 0 && errno != EEXIST) {
      if (error) *error = cur + ": cannot create folder: " + std::strerror(errno);
      return false;
    }
  }
  struct stat st;
  if (stat(path.c_str(), &st) != 0 || !S_ISDIR(st.st_mode)) {
    if (error) *error = path + ": not a folder";
    return false;
  }
  return true;
}

bool FileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0;
}

}  // namespace vsn
