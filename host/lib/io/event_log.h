// LCM event logs (the lcm-logger format), read with their framing checked.
//
// An event is a 28-byte big-endian header -- magic 0xEDA1DA01 (int32), event
// number (int64), receive time in µs (int64), channel length (int32), data
// length (int32) -- then the channel name and the payload. liblcm 1.3.1's
// reader trusts both lengths: a data length of 0x7fffffff segfaults it and a
// merely too large one swallows the rest of the file. This reader accepts an
// event only when its lengths fit in what is left of the file, its channel
// is printable, and no magic hides inside its claimed span unless the next
// event's magic (or the end of the file) follows it; otherwise it skips
// ahead to the next magic and counts what it skipped.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace vsn {

constexpr uint32_t kEventLogMagic = 0xEDA1DA01u;
constexpr int kEventLogHeaderBytes = 28;
constexpr int kEventLogMaxChannel = 255;                // bytes of a channel name
constexpr int64_t kEventLogMaxData = int64_t{1} << 26;  // 64 MiB per event

struct LogEvent {
  int64_t eventnum = 0;
  int64_t timestamp_us = 0;  // receive time, µs
  std::string channel;
  std::vector<uint8_t> data;
};

struct EventLogStats {
  int64_t events = 0;         // events read
  int64_t bad_spans = 0;      // places where the framing was broken (each resynchronised)
  int64_t skipped_bytes = 0;  // bytes skipped there, and a truncated last event
};

// Reads events one by one from a file descriptor (a regular file, or a
// memfd in the fuzzer). Memory is bounded by the file size and
// kEventLogMaxData. Not thread-safe.
class EventLogReader {
 public:
  EventLogReader() = default;
  ~EventLogReader();
  EventLogReader(const EventLogReader&) = delete;
  EventLogReader& operator=(const EventLogReader&) = delete;

  // Opens a log. False (with "PATH: reason") when it cannot be read.
  bool Open(const std::string& path, std::string* error);
  // Reads from fd (not owned; must stay open), e.g. in tests and fuzzers.
  bool OpenFd(int fd, const std::string& name, std::string* error);
  // The next good event. False at the end of the log or on a read error
  // (error() then says which).
  bool Next(LogEvent* ev);

  const EventLogStats& stats() const { return stats_; }
  const std::string& error() const { return error_; }

 private:
  bool ReadAt(int64_t off, void* dst, size_t n);
  int64_t FindMagic(int64_t from);
  void Skip(int64_t from, int64_t to);

  int fd_ = -1;
  bool owned_ = false;
  std::string name_;
  int64_t size_ = 0;  // file size at open
  int64_t pos_ = 0;   // offset of the next header
  std::vector<uint8_t> buf_;
  int64_t buf_off_ = 0;
  EventLogStats stats_;
  std::string error_;
};

// Appends one event in the lcm-logger format. False when the write fails.
bool WriteLogEvent(FILE* f, int64_t eventnum, int64_t timestamp_us, const std::string& channel,
                   const void* data, int32_t len);

}  // namespace vsn
