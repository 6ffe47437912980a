// Small file helpers shared by every writer: the one atomic writer, whole-file
// reads and error text.
#pragma once

#include <cstdio>
#include <string>

namespace vsn {

// The one atomic writer of the host: every output file, streaming ones
// included, is written to a temporary in the target's folder and renamed into
// place, so a reader never sees a half-written file and a failure leaves the
// old file (if any) intact.
//
// The temporary is ".NAME.XXXXXX.partial" beside NAME, created by mkstemps(3)
// (O_CREAT|O_EXCL: a unique name, never an existing file or a symlink planted
// there), so two writers of one path never share a temporary (the last
// rename wins, neither output is corrupt), and a stale temporary of a killed
// run is recognisable by its name.
class AtomicFile {
 public:
  AtomicFile() = default;
  ~AtomicFile();  // discards the temporary unless published
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Creates the temporary. False (with "PATH: reason") on failure.
  bool Open(const std::string& path, std::string* error);
  // The temporary, open for writing (binary); nullptr before Open.
  FILE* file() const { return f_; }
  // Flushes, fsyncs and closes the temporary (mode 0666 & ~umask). False when
  // any write failed (then the temporary is removed).
  bool Close(std::string* error);
  // Renames the closed temporary into place. False when that fails (then the
  // temporary is removed).
  bool Publish(std::string* error);
  // Close() and Publish().
  bool Commit(std::string* error);
  // Removes the temporary (closed or not); nothing is renamed.
  void Discard();

  const std::string& path() const { return path_; }
  const std::string& temp_path() const { return tmp_; }

 private:
  std::string path_, tmp_;
  FILE* f_ = nullptr;
  bool closed_ = false;  // Close() succeeded: the temporary is complete
};

// The temporary name AtomicFile uses for `path` before mkstemps fills in the
// X's: "DIR/.NAME.XXXXXX.partial".
std::string AtomicTempTemplate(const std::string& path);

// Writes `contents` to `path` through AtomicFile. Creates no folders.
bool AtomicWriteFile(const std::string& path, const std::string& contents, std::string* error);

// Reads a whole file. False (with "PATH: reason") if it cannot be read.
bool ReadWholeFile(const std::string& path, std::string* contents, std::string* error);

// mkdir -p. False with a reason on failure.
bool MakeDirs(const std::string& path, std::string* error);

bool FileExists(const std::string& path);

}  // namespace vsn
