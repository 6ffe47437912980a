#include "host/lib/io/event_log.h"

#include <algorithm>
#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

namespace vsn {

namespace {

constexpr size_t kWindow = size_t{1} << 20;  // read-ahead window

uint32_t Be32(const uint8_t* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}
uint64_t Be64(const uint8_t* p) {
  return (uint64_t{Be32(p)} << 32) | uint64_t{Be32(p + 4)};
}
void PutBe32(uint8_t* p, uint32_t v) {
  p[0] = static_cast<uint8_t>(v >> 24);
  p[1] = static_cast<uint8_t>(v >> 16);
  p[2] = static_cast<uint8_t>(v >> 8);
  p[3] = static_cast<uint8_t>(v);
}
void PutBe64(uint8_t* p, uint64_t v) {
  PutBe32(p, static_cast<uint32_t>(v >> 32));
  PutBe32(p + 4, static_cast<uint32_t>(v));
}

}  // namespace

EventLogReader::~EventLogReader() {
  if (owned_ && fd_ >= 0) close(fd_);
}

bool EventLogReader::Open(const std::string& path, std::string* error) {
  const int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (error) *error = path + ": cannot open the log: " + std::strerror(errno);
    return false;
  }
  if (!OpenFd(fd, path, error)) {
    close(fd);
    return false;
  }
  owned_ = true;
  return true;
}

bool EventLogReader::OpenFd(int fd, const std::string& name, std::string* error) {
  struct stat st;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    if (error) *error = name + ": not a regular file";
    return false;
  }
  fd_ = fd;
  name_ = name;
  size_ = static_cast<int64_t>(st.st_size);
  pos_ = 0;
  buf_.clear();
  buf_off_ = 0;
  stats_ = EventLogStats{};
  error_.clear();
  return true;
}

// n bytes at off into dst, through the window; false past the end or on error.
bool EventLogReader::ReadAt(int64_t off, void* dst, size_t n) {
  if (off < 0 || off > size_ || static_cast<int64_t>(n) > size_ - off) return false;
  auto* out = static_cast<uint8_t*>(dst);
  if (off >= buf_off_ &&
      off + static_cast<int64_t>(n) <= buf_off_ + static_cast<int64_t>(buf_.size())) {
    std::memcpy(out, buf_.data() + (off - buf_off_), n);
    return true;
  }
  if (n > kWindow) {  // a large payload: straight into dst
    size_t done = 0;
    while (done < n) {
      const ssize_t r = pread(fd_, out + done, n - done, off + static_cast<int64_t>(done));
      if (r < 0 && errno == EINTR) continue;
      if (r <= 0) {
        error_ = name_ + ": read error: " + (r < 0 ? std::strerror(errno) : "file shrank");
        return false;
      }
      done += static_cast<size_t>(r);
    }
    return true;
  }
  const size_t want = static_cast<size_t>(std::min<int64_t>(kWindow, size_ - off));
  buf_.resize(want);
  buf_off_ = off;
  size_t got = 0;
  while (got < want) {
    const ssize_t r = pread(fd_, buf_.data() + got, want - got, off + static_cast<int64_t>(got));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) {
      buf_.clear();
      error_ = name_ + ": read error: " + (r < 0 ? std::strerror(errno) : "file shrank");
      return false;
    }
    got += static_cast<size_t>(r);
  }
  std::memcpy(out, buf_.data(), n);
  return true;
}

// The offset of the next magic at or after `from`, or size_ when there is none.
int64_t EventLogReader::FindMagic(int64_t from) {
  static const uint8_t kMagic[4] = {0xED, 0xA1, 0xDA, 0x01};
  while (size_ - from >= 4) {
    uint8_t b[4];
    if (!ReadAt(from, b, 4)) return size_;  // (fills the window at `from`)
    const int64_t end = std::min<int64_t>(size_, buf_off_ + static_cast<int64_t>(buf_.size()));
    const uint8_t* base = buf_.data() + (from - buf_off_);
    const size_t len = static_cast<size_t>(end - from);
    const void* hit = memmem(base, len, kMagic, 4);
    if (hit) return from + (static_cast<const uint8_t*>(hit) - base);
    if (end >= size_) break;
    from = end - 3;  // a magic may straddle the window's end
  }
  return size_;
}

void EventLogReader::Skip(int64_t from, int64_t to) {
  ++stats_.bad_spans;
  stats_.skipped_bytes += to - from;
  pos_ = to;
}

bool EventLogReader::Next(LogEvent* ev) {
  if (fd_ < 0) return false;
  while (pos_ < size_) {
    if (size_ - pos_ < kEventLogHeaderBytes) {  // a truncated last header
      Skip(pos_, size_);
      return false;
    }
    uint8_t h[kEventLogHeaderBytes];
    if (!ReadAt(pos_, h, sizeof(h))) return false;
    const uint32_t magic = Be32(h);
    const int64_t chlen = static_cast<int32_t>(Be32(h + 20));
    const int64_t dlen = static_cast<int32_t>(Be32(h + 24));
    const int64_t left = size_ - pos_ - kEventLogHeaderBytes;
    const bool framed = magic == kEventLogMagic && chlen >= 1 && chlen <= kEventLogMaxChannel &&
                        dlen >= 0 && dlen <= kEventLogMaxData && chlen + dlen <= left;
    if (framed) {
      const int64_t end = pos_ + kEventLogHeaderBytes + chlen + dlen;
      std::string channel(static_cast<size_t>(chlen), '\0');
      uint8_t next[4] = {0, 0, 0, 0};
      bool ok = ReadAt(pos_ + kEventLogHeaderBytes, channel.data(), channel.size());
      if (!ok && !error_.empty()) return false;
      ok = ok &&
           std::all_of(channel.begin(), channel.end(), [](char c) { return c > 0x20 && c < 0x7f; });
      // The next event's magic should follow (or the end of the file). When
      // it does not, a magic inside the claimed span means the length
      // swallowed the next event (a wrong length that still fits the file):
      // the event is bad. Otherwise garbage follows a good event.
      if (ok && size_ - end >= 4 && !(ReadAt(end, next, 4) && Be32(next) == kEventLogMagic)) {
        if (!error_.empty()) return false;
        ok = FindMagic(pos_ + 1) >= end;
      }
      if (ok) {
        ev->eventnum = static_cast<int64_t>(Be64(h + 4));
        ev->timestamp_us = static_cast<int64_t>(Be64(h + 12));
        ev->channel = std::move(channel);
        ev->data.resize(static_cast<size_t>(dlen));
        if (dlen > 0 && !ReadAt(pos_ + kEventLogHeaderBytes + chlen, ev->data.data(),
                                static_cast<size_t>(dlen)))
          return false;
        pos_ = end;
        ++stats_.events;
        return true;
      }
      if (!error_.empty()) return false;
    }
    // Broken framing: go on at the next magic after this one.
    const int64_t from = pos_;
    Skip(from, FindMagic(from + 1));
    if (!error_.empty()) return false;
  }
  return false;
}

bool WriteLogEvent(FILE* f, int64_t eventnum, int64_t timestamp_us, const std::string& channel,
                   const void* data, int32_t len) {
  if (len < 0 || channel.empty() || channel.size() > kEventLogMaxChannel) return false;
  uint8_t h[kEventLogHeaderBytes];
  PutBe32(h, kEventLogMagic);
  PutBe64(h + 4, static_cast<uint64_t>(eventnum));
  PutBe64(h + 12, static_cast<uint64_t>(timestamp_us));
  PutBe32(h + 20, static_cast<uint32_t>(channel.size()));
  PutBe32(h + 24, static_cast<uint32_t>(len));
  return std::fwrite(h, 1, sizeof(h), f) == sizeof(h) &&
         std::fwrite(channel.data(), 1, channel.size(), f) == channel.size() &&
         (len == 0 ||
          std::fwrite(data, 1, static_cast<size_t>(len), f) == static_cast<size_t>(len));
}

}  // namespace vsn
