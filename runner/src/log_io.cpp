#include "pcvpc/runner/log_io.hpp"

#include <lcm/lcm-cpp.hpp>

#include <stdexcept>

namespace pcvpc::runner {

std::int64_t readLog(
    const std::string& path,
    const std::function<void(const std::string&, std::int64_t, const void*, int)>& fn) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error("cannot open LCM log " + path);
  std::int64_t n = 0;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    fn(e->channel, e->timestamp, e->data, e->datalen);
    ++n;
  }
  return n;
}

LogWriter::LogWriter(const std::string& path) : log_(std::make_unique<lcm::LogFile>(path, "w")) {
  if (!log_->good()) throw std::runtime_error("cannot write LCM log " + path);
}

LogWriter::~LogWriter() = default;

void LogWriter::write(const std::string& channel, std::int64_t utime, const void* data, int size) {
  lcm::LogEvent e;
  e.eventnum = 0;  // assigned by the writer
  e.timestamp = utime;
  e.channel = channel;
  e.datalen = size;
  e.data = const_cast<void*>(data);
  log_->writeEvent(&e);
}

}  // namespace pcvpc::runner
