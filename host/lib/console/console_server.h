// The HTTP server of the live page (`vsncal capture --http`, `vsncal track
// --http`), on civetweb: the page at /, the latest state snapshot (JSON) at
// /state, the same pushed as Server-Sent Events at /events, POST /stop,
// POST /config (the cameras' settings, console_config.h) and, once set
// (SetReport: `capture --calibrate`), the calibration's report at /report.
//
// Access. `--http PORT` binds 127.0.0.1; `--http ADDR:PORT` binds ADDR. A
// random token is made at start and printed in the page's URL
// (http://ADDR:PORT/?token=...). On a non-loopback address every request
// without it gets 403; on loopback the page and the state can be read
// without it. Whatever the address, POST /stop and POST /config (the only
// requests that change anything) need the token: as ?token= or the
// X-Vsn-Token header.
//
// The producer (capture or track thread) only calls Publish: the new
// snapshot is swapped in under a mutex held for the swap alone; the server's
// threads send it. A slow browser skips snapshots (each client is sent the
// newest one when it is ready for more) and never holds the producer.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>

namespace vsn {

struct HttpAddress {
  std::string host = "127.0.0.1";  // a numeric IPv4 address
  int port = 0;                    // 0: any free port (the URL tells which)
  bool loopback = true;            // 127.0.0.0/8
};

// "PORT" (127.0.0.1:PORT) or "ADDR:PORT" (ADDR numeric IPv4). False with
// *error naming what is wrong.
bool ParseHttpAddress(const std::string& text, HttpAddress* out, std::string* error);

struct ConsoleServerOptions {
  HttpAddress address;
  std::string page;                   // the HTML served at /
  std::atomic<bool>* stop = nullptr;  // set by POST /stop (null: no stop, 404)
  int threads = 16;                   // civetweb workers (each SSE client holds one)
  // POST /config: the body (at most kMaxConfigBody bytes) to the HTTP status
  // and one line of reply (JSON when 200, the reason otherwise). Called on a
  // server thread. Null: 404.
  std::function<int(const std::string& body, std::string* reply)> on_config;
  static constexpr size_t kMaxConfigBody = 4096;
};

struct ConsoleServerImpl;  // console_server.cc

class ConsoleServer {
 public:
  ConsoleServer();
  ~ConsoleServer();  // Stop()
  ConsoleServer(const ConsoleServer&) = delete;
  ConsoleServer& operator=(const ConsoleServer&) = delete;

  // Binds and starts the server threads. False with *error (e.g. the port
  // is taken, the address is not this host's).
  bool Start(const ConsoleServerOptions& options, std::string* error);
  // The new snapshot (one line of JSON): what /state and /events serve next.
  void Publish(std::string json);
  // The HTML served at GET /report from now on (404 before), with the page's
  // access rules.
  void SetReport(std::string html);
  // Each event client is sent the last snapshot, then the server stops.
  void Stop();

  std::string url() const;  // http://ADDR:PORT/?token=TOKEN
  const std::string& token() const;
  int event_clients() const;  // connected to /events now

 private:
  std::unique_ptr<ConsoleServerImpl> impl_;
};

}  // namespace vsn
