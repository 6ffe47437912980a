// Small file helpers shared by every writer: the one atomic writer, whole-file
// reads and error text.
#pragma once

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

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
// Inside a DeferredRenames scope (this thread) the temporary is written and
// closed at once but renamed only by the scope's Publish().
bool AtomicWriteFile(const std::string& path, const std::string& contents, std::string* error);

// A folder written as a whole (a dataset, a simulator's output): while one
// of these lives, every AtomicWriteFile of this thread writes its temporary
// and defers the rename; Publish() renames them all, last. A write error
// (a full disk) therefore leaves every old file in place and nothing new.
// Without Publish() the temporaries are removed. A scope opened inside
// another joins it: its Publish() is a no-op, the outer one renames.
class DeferredRenames {
 public:
  DeferredRenames();
  ~DeferredRenames();
  DeferredRenames(const DeferredRenames&) = delete;
  DeferredRenames& operator=(const DeferredRenames&) = delete;

  // Renames every staged file into place, in the order written. False on
  // the first failure (the remaining temporaries are removed).
  bool Publish(std::string* error);
  // Takes a closed AtomicFile to rename at Publish().
  void Stage(std::unique_ptr<AtomicFile> file);
  // The innermost scope of this thread, or nullptr.
  static DeferredRenames* Current();

 private:
  DeferredRenames* outer_;
  std::vector<std::unique_ptr<AtomicFile>> staged_;
};

// Reads a whole regular file of at most kMaxReadFileBytes. False (with
// "PATH: reason") if it cannot be read, is not a regular file (/dev/zero, a
// FIFO) or is larger.
constexpr long long kMaxReadFileBytes = 4LL << 30;
bool ReadWholeFile(const std::string& path, std::string* contents, std::string* error);

// mkdir -p. False with a reason on failure.
bool MakeDirs(const std::string& path, std::string* error);

bool FileExists(const std::string& path);

}  // namespace vsn
