#include "host/lib/console/console_server.h"

#include <arpa/inet.h>
#include <civetweb.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <random>
#include <vector>

namespace vsn {

bool ParseHttpAddress(const std::string& text, HttpAddress* out, std::string* error) {
  HttpAddress a;
  const size_t colon = text.rfind(':');
  const std::string port = colon == std::string::npos ? text : text.substr(colon + 1);
  if (colon != std::string::npos) a.host = text.substr(0, colon);
  char* end = nullptr;
  const long p = port.empty() ? -1 : std::strtol(port.c_str(), &end, 10);
  if (p < 0 || p > 65535 || *end != '\0') {
    *error = "--http '" + text + "': needs PORT or ADDR:PORT with PORT 0..65535";
    return false;
  }
  a.port = static_cast<int>(p);
  in_addr in{};
  if (inet_pton(AF_INET, a.host.c_str(), &in) != 1) {
    *error = "--http '" + text + "': '" + a.host + "' is not a numeric IPv4 address";
    return false;
  }
  a.loopback = (ntohl(in.s_addr) >> 24) == 127;
  *out = a;
  return true;
}

struct ConsoleServerImpl {
  ConsoleServerOptions opt;
  std::string token;
  int port = 0;
  mg_context* ctx = nullptr;
  bool library = false;

  std::mutex mu;  // guards snapshot, version, stopping (held for swaps and checks only)
  std::condition_variable cv;
  std::shared_ptr<const std::string> snapshot = std::make_shared<const std::string>("{}");
  std::shared_ptr<const std::string> report;  // GET /report (null: 404)
  uint64_t version = 0;
  bool stopping = false;
  std::atomic<int> clients{0};

  std::shared_ptr<const std::string> Latest(uint64_t* v) {
    std::lock_guard<std::mutex> lock(mu);
    *v = version;
    return snapshot;
  }
};

namespace {

std::string MakeToken() {
  std::random_device rd;  // /dev/urandom
  std::string t;
  static const char kHex[] = "0123456789abcdef";
  for (int i = 0; i < 8; ++i) {
    const uint32_t r = rd();
    for (int k = 0; k < 4; ++k) {
      t += kHex[(r >> (8 * k + 4)) & 15];
      t += kHex[(r >> (8 * k)) & 15];
    }
  }
  return t;
}

bool SameToken(const std::string& a, const std::string& b) {
  if (a.size() != b.size() || a.empty()) return false;
  unsigned char d = 0;
  for (size_t i = 0; i < a.size(); ++i) d |= static_cast<unsigned char>(a[i] ^ b[i]);
  return d == 0;
}

// The token of a request: ?token= or the X-Vsn-Token header ("" = none).
std::string RequestToken(mg_connection* conn) {
  const mg_request_info* ri = mg_get_request_info(conn);
  if (ri->query_string) {
    char buf[128];
    const int n =
        mg_get_var(ri->query_string, std::strlen(ri->query_string), "token", buf, sizeof(buf));
    if (n > 0) return std::string(buf, static_cast<size_t>(n));
  }
  const char* h = mg_get_header(conn, "X-Vsn-Token");
  return h ? h : "";
}

int Reply(mg_connection* conn, int status, const char* reason, const char* type,
          const std::string& body, const char* extra_headers = "") {
  // Written whole with mg_write: civetweb's mg_printf formats on its worker
  // threads' small stacks (too small under ASan).
  std::string r = "HTTP/1.1 " + std::to_string(status) + " " + reason +
                  "\r\nContent-Type: " + type +
                  "\r\nContent-Length: " + std::to_string(body.size()) +
                  "\r\nCache-Control: no-store\r\nX-Content-Type-Options: nosniff\r\n" +
                  extra_headers + "Connection: close\r\n\r\n";
  if (mg_get_request_info(conn)->request_method != std::string("HEAD")) r += body;
  mg_write(conn, r.data(), r.size());
  return status;
}

// The page may load nothing from anywhere: its script and style are inline,
// it talks only to this server.
constexpr char kPageHeaders[] =
    "Content-Security-Policy: default-src 'none'; script-src 'unsafe-inline'; "
    "style-src 'unsafe-inline'; img-src data:; connect-src 'self'; base-uri 'none'; "
    "form-action 'none'; frame-ancestors 'none'\r\n"
    "Referrer-Policy: no-referrer\r\n";

int Handle(mg_connection* conn, void* data) {
  ConsoleServerImpl* s = static_cast<ConsoleServerImpl*>(data);
  const mg_request_info* ri = mg_get_request_info(conn);
  const std::string method = ri->request_method ? ri->request_method : "";
  const std::string path = ri->local_uri ? ri->local_uri : "";
  const bool has_token = SameToken(RequestToken(conn), s->token);
  if (!has_token && !s->opt.address.loopback)
    return Reply(conn, 403, "Forbidden", "text/plain", "403: the page's URL has a token\n");
  if (path == "/stop") {
    if (method != "POST")
      return Reply(conn, 405, "Method Not Allowed", "text/plain", "405: POST only\n",
                   "Allow: POST\r\n");
    if (!has_token)
      return Reply(conn, 403, "Forbidden", "text/plain", "403: stopping needs the token\n");
    if (!s->opt.stop) return Reply(conn, 404, "Not Found", "text/plain", "404: no stop here\n");
    s->opt.stop->store(true);
    return Reply(conn, 200, "OK", "application/json", "{\"stopping\":true}\n");
  }
  if (path == "/config") {
    if (method != "POST")
      return Reply(conn, 405, "Method Not Allowed", "text/plain", "405: POST only\n",
                   "Allow: POST\r\n");
    if (!has_token)
      return Reply(conn, 403, "Forbidden", "text/plain", "403: settings need the token\n");
    if (!s->opt.on_config)
      return Reply(conn, 404, "Not Found", "text/plain", "404: no live cameras to set\n");
    std::string body;
    char buf[1024];
    int n = 0;
    while (body.size() <= ConsoleServerOptions::kMaxConfigBody &&
           (n = mg_read(conn, buf, sizeof(buf))) > 0)
      body.append(buf, static_cast<size_t>(n));
    if (body.size() > ConsoleServerOptions::kMaxConfigBody)
      return Reply(conn, 400, "Bad Request", "text/plain",
                   "400: the body is larger than " +
                       std::to_string(ConsoleServerOptions::kMaxConfigBody) + " bytes\n");
    std::string reply;
    const int status = s->opt.on_config(body, &reply);
    if (status == 200) return Reply(conn, 200, "OK", "application/json", reply + "\n");
    const bool bad = status == 400;
    return Reply(conn, bad ? 400 : 500, bad ? "Bad Request" : "Internal Server Error", "text/plain",
                 std::to_string(bad ? 400 : 500) + ": " + reply + "\n");
  }
  if (method != "GET" && method != "HEAD")
    return Reply(conn, 405, "Method Not Allowed", "text/plain", "405: GET only\n",
                 "Allow: GET\r\n");
  if (path == "/" || path == "/index.html")
    return Reply(conn, 200, "OK", "text/html; charset=utf-8", s->opt.page, kPageHeaders);
  if (path == "/report") {
    std::shared_ptr<const std::string> report;
    {
      std::lock_guard<std::mutex> lock(s->mu);
      report = s->report;
    }
    if (!report) return Reply(conn, 404, "Not Found", "text/plain", "404: no report yet\n");
    return Reply(conn, 200, "OK", "text/html; charset=utf-8", *report, kPageHeaders);
  }
  if (path == "/state") {
    uint64_t v = 0;
    const auto snap = s->Latest(&v);
    return Reply(conn, 200, "OK", "application/json", *snap);
  }
  if (path != "/events") return Reply(conn, 404, "Not Found", "text/plain", "404\n");
  // Each event client holds a worker thread: two are kept for the rest.
  if (s->clients.load() >= s->opt.threads - 2)
    return Reply(conn, 503, "Service Unavailable", "text/plain", "503: too many event clients\n");

  // Server-Sent Events: the newest snapshot whenever there is a new one, a
  // comment every 2 s otherwise (a dead client fails the write and ends).
  static const char kEventHeaders[] =
      "HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-store\r\n"
      "X-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n";
  mg_write(conn, kEventHeaders, sizeof(kEventHeaders) - 1);
  s->clients.fetch_add(1);
  uint64_t sent = UINT64_MAX;
  for (;;) {
    std::shared_ptr<const std::string> snap;
    bool last = false;
    {
      std::unique_lock<std::mutex> lock(s->mu);
      s->cv.wait_for(lock, std::chrono::seconds(2),
                     [&] { return s->stopping || s->version != sent; });
      last = s->stopping;
      if (s->version != sent) {
        snap = s->snapshot;
        sent = s->version;
      }
    }
    bool ok = true;
    if (snap) {
      std::string ev = "data: " + *snap + "\n\n";
      ok = mg_write(conn, ev.data(), ev.size()) > 0;
    } else if (!last) {
      ok = mg_write(conn, ": -\n\n", 5) > 0;
    }
    if (!ok || last) break;
  }
  {
    std::lock_guard<std::mutex> lock(s->mu);
    s->clients.fetch_sub(1);
  }
  s->cv.notify_all();  // Stop() waits for the last snapshot to be out
  return 200;
}

int QuietLog(const mg_connection*, const char*) {
  return 1;  // civetweb's own messages are not ours to print
}

}  // namespace

ConsoleServer::ConsoleServer() : impl_(std::make_unique<ConsoleServerImpl>()) {}

ConsoleServer::~ConsoleServer() {
  Stop();
}

bool ConsoleServer::Start(const ConsoleServerOptions& options, std::string* error) {
  Stop();
  impl_->opt = options;
  impl_->token = MakeToken();
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->stopping = false;
  }
  mg_init_library(0);
  impl_->library = true;
  const std::string listen = options.address.host + ":" + std::to_string(options.address.port);
  impl_->opt.threads = std::max(4, options.threads);
  const std::string threads = std::to_string(impl_->opt.threads);
  const char* opts[] = {
      "listening_ports", listen.c_str(),      "num_threads", threads.c_str(), "request_timeout_ms",
      "10000",           "enable_keep_alive", "no",          nullptr};
  mg_callbacks cb{};
  cb.log_message = &QuietLog;
  impl_->ctx = mg_start(&cb, impl_.get(), opts);
  if (!impl_->ctx) {
    *error = "cannot serve the live page on " + listen +
             " (port taken, or not an address of this host?)";
    Stop();
    return false;
  }
  mg_set_request_handler(impl_->ctx, "/", &Handle, impl_.get());
  mg_server_port ports[4];
  const int n = mg_get_server_ports(impl_->ctx, 4, ports);
  impl_->port = n > 0 ? ports[0].port : options.address.port;
  return true;
}

void ConsoleServer::Publish(std::string json) {
  auto snap = std::make_shared<const std::string>(std::move(json));
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->snapshot.swap(snap);
    ++impl_->version;
  }
  impl_->cv.notify_all();
  // snap (the previous snapshot) is released here, outside the lock.
}

void ConsoleServer::SetReport(std::string html) {
  auto report = std::make_shared<const std::string>(std::move(html));
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->report.swap(report);
}

void ConsoleServer::Stop() {
  if (impl_->ctx) {
    {
      std::lock_guard<std::mutex> lock(impl_->mu);
      impl_->stopping = true;
    }
    impl_->cv.notify_all();
    {
      // civetweb writes nothing once stopping: the event clients get their
      // last snapshot first (a stuck one is given up after 2 s).
      std::unique_lock<std::mutex> lock(impl_->mu);
      impl_->cv.wait_for(lock, std::chrono::seconds(2), [&] { return impl_->clients.load() == 0; });
    }
    mg_stop(impl_->ctx);
    impl_->ctx = nullptr;
  }
  if (impl_->library) {
    mg_exit_library();
    impl_->library = false;
  }
}

std::string ConsoleServer::url() const {
  return "http://" + impl_->opt.address.host + ":" + std::to_string(impl_->port) +
         "/?token=" + impl_->token;
}

const std::string& ConsoleServer::token() const {
  return impl_->token;
}

int ConsoleServer::event_clients() const {
  return impl_->clients.load();
}

}  // namespace vsn
