// Fuzzes the checked LCM event-log reader (host/lib/io/event_log.h) on a memfd
// holding the input: it must never crash, never allocate more than the
// input's size per event, account for every byte (events + skipped = size),
// and hand out only events whose lengths fit.
#include <cstdint>
#include <string>

#include <sys/mman.h>
#include <unistd.h>

#include "host/lib/io/event_log.h"
#include "tests/fuzz/fuzz_require.h"

using vsn_fuzz::Require;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 1 << 20) return 0;
  const int fd = memfd_create("fuzz_event_log", MFD_CLOEXEC);
  if (fd < 0) return 0;
  if (size > 0 && write(fd, data, size) != static_cast<ssize_t>(size)) {
    close(fd);
    return 0;
  }
  {
    vsn::EventLogReader reader;
    std::string error;
    Require(reader.OpenFd(fd, "fuzz.lcmlog", &error));
    vsn::LogEvent ev;
    int64_t bytes = 0;
    while (reader.Next(&ev)) {
      Require(!ev.channel.empty() && ev.channel.size() <= vsn::kEventLogMaxChannel);
      Require(ev.data.size() <= size);
      bytes += vsn::kEventLogHeaderBytes + static_cast<int64_t>(ev.channel.size() + ev.data.size());
    }
    Require(reader.error().empty());
    Require(bytes + reader.stats().skipped_bytes == static_cast<int64_t>(size));
  }
  close(fd);
  return 0;
}
