// The live page's server (host/lib/console/console_server.h) on 127.0.0.1: the
// --http address forms, the snapshot served at /state, the token rules on
// loopback, and that a client which never reads does not hold Publish.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <string>

#include "host/lib/console/console_server.h"
#include "tests/cmocka_cxx.h"

using vsn::ConsoleServer;
using vsn::ConsoleServerOptions;
using vsn::HttpAddress;

namespace {

// The port of the URL http://127.0.0.1:PORT/?token=...
int PortOf(const std::string& url) {
  const size_t a = url.find(':', 7) + 1;
  return std::stoi(url.substr(a, url.find('/', a) - a));
}

int Connect(int port) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(static_cast<uint16_t>(port));
  sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof(sa)) != 0) {
    close(fd);
    return -1;
  }
  return fd;
}

// One request; the whole response (the server closes the connection).
std::string Request(int port, const std::string& head) {
  const int fd = Connect(port);
  if (fd < 0) return "";
  const std::string req = head + "\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n";
  if (write(fd, req.data(), req.size()) != static_cast<ssize_t>(req.size())) {
    close(fd);
    return "";
  }
  std::string out;
  char buf[4096];
  ssize_t n;
  while ((n = read(fd, buf, sizeof(buf))) > 0) out.append(buf, static_cast<size_t>(n));
  close(fd);
  return out;
}

int Status(const std::string& response) {
  return response.size() > 12 ? std::atoi(response.c_str() + 9) : 0;
}

void test_parse_address(void**) {
  HttpAddress a;
  std::string e;
  assert_true(vsn::ParseHttpAddress("8080", &a, &e));
  assert_string_equal(a.host.c_str(), "127.0.0.1");
  assert_int_equal(a.port, 8080);
  assert_true(a.loopback);
  assert_true(vsn::ParseHttpAddress("10.200.0.1:80", &a, &e));
  assert_string_equal(a.host.c_str(), "10.200.0.1");
  assert_false(a.loopback);
  assert_true(vsn::ParseHttpAddress("127.3.2.1:0", &a, &e));
  assert_true(a.loopback);
  assert_int_equal(a.port, 0);
  assert_true(vsn::ParseHttpAddress("0.0.0.0:9000", &a, &e));
  assert_false(a.loopback);
  for (const char* bad :
       {"", "x", "80x", "-1", "65536", "1.2.3.4:", "host:80", "1.2.3:80", "::1:80", ":80"}) {
    e.clear();
    assert_false(vsn::ParseHttpAddress(bad, &a, &e));
    assert_true(e.find("--http") != std::string::npos);
  }
}

void test_serves_snapshot_and_token_rules(void**) {
  std::atomic<bool> stop{false};
  ConsoleServer s;
  ConsoleServerOptions o;
  o.page = "<!DOCTYPE html><p>page</p>";
  o.stop = &stop;
  std::string e;
  assert_true(vsn::ParseHttpAddress("0", &o.address, &e));
  assert_true(s.Start(o, &e));
  const int port = PortOf(s.url());
  assert_true(port > 0);
  assert_int_equal(s.token().size(), 64);
  assert_true(s.url().find("?token=" + s.token()) != std::string::npos);

  s.Publish("{\"a\":1}");
  std::string r = Request(port, "GET /state HTTP/1.1");
  assert_int_equal(Status(r), 200);
  assert_true(r.find("\r\n\r\n{\"a\":1}") != std::string::npos);
  s.Publish("{\"a\":2}");
  assert_true(Request(port, "GET /state HTTP/1.1").find("{\"a\":2}") != std::string::npos);
  r = Request(port, "GET / HTTP/1.1");
  assert_int_equal(Status(r), 200);
  assert_true(r.find("Content-Security-Policy: default-src 'none'") != std::string::npos);
  assert_true(r.find("<p>page</p>") != std::string::npos);
  assert_int_equal(Status(Request(port, "GET /nothing HTTP/1.1")), 404);
  assert_int_equal(Status(Request(port, "POST /state HTTP/1.1")), 405);

  // Loopback: reading is open, stopping needs the token.
  assert_int_equal(Status(Request(port, "POST /stop HTTP/1.1")), 403);
  assert_int_equal(Status(Request(port, "POST /stop?token=nope HTTP/1.1")), 403);
  assert_int_equal(Status(Request(port, "GET /stop?token=" + s.token() + " HTTP/1.1")), 405);
  assert_false(stop.load());
  assert_int_equal(Status(Request(port, "POST /stop HTTP/1.1\r\nX-Vsn-Token: " + s.token())), 200);
  assert_true(stop.load());
  s.Stop();
  assert_true(Connect(port) < 0);
}

void test_stalled_client_does_not_hold_publish(void**) {
  ConsoleServer s;
  ConsoleServerOptions o;
  std::string e;
  assert_true(vsn::ParseHttpAddress("0", &o.address, &e));
  assert_true(s.Start(o, &e));
  const int port = PortOf(s.url());
  // An event client that never reads: its socket buffers fill, its server
  // thread blocks in the write.
  const int fd = Connect(port);
  assert_true(fd >= 0);
  int small = 4096;
  setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
  const std::string req = "GET /events HTTP/1.1\r\nHost: x\r\n\r\n";
  assert_int_equal(write(fd, req.data(), req.size()), static_cast<ssize_t>(req.size()));
  for (int i = 0; i < 200 && s.event_clients() == 0; ++i) usleep(10000);
  assert_int_equal(s.event_clients(), 1);
  const std::string big(200000, 'x');
  const auto t0 = std::chrono::steady_clock::now();
  double worst = 0;
  for (int i = 0; i < 500; ++i) {
    const auto a = std::chrono::steady_clock::now();
    s.Publish("{\"i\":" + std::to_string(i) + ",\"pad\":\"" + big + "\"}");
    worst = std::max(worst,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // 100 MB offered to a client that takes none: Publish never waits for it.
  assert_true(total < 2.0);
  assert_true(worst < 0.2);
  // Others are still served, the newest snapshot.
  assert_true(Request(port, "GET /state HTTP/1.1").find("{\"i\":499,") != std::string::npos);
  close(fd);
  s.Stop();
}

void test_event_clients_bounded(void**) {
  ConsoleServer s;
  ConsoleServerOptions o;
  o.threads = 4;  // two event clients, two workers kept for the rest
  std::string e;
  assert_true(vsn::ParseHttpAddress("0", &o.address, &e));
  assert_true(s.Start(o, &e));
  const int port = PortOf(s.url());
  const std::string req = "GET /events HTTP/1.1\r\nHost: x\r\n\r\n";
  int fds[2];
  for (int& fd : fds) {
    fd = Connect(port);
    assert_int_equal(write(fd, req.data(), req.size()), static_cast<ssize_t>(req.size()));
  }
  for (int i = 0; i < 200 && s.event_clients() < 2; ++i) usleep(10000);
  assert_int_equal(s.event_clients(), 2);
  assert_int_equal(Status(Request(port, "GET /events HTTP/1.1")), 503);
  assert_int_equal(Status(Request(port, "GET /state HTTP/1.1")), 200);
  for (int fd : fds) close(fd);
  s.Stop();
}

}  // namespace

int main() {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parse_address),
      cmocka_unit_test(test_serves_snapshot_and_token_rules),
      cmocka_unit_test(test_stalled_client_does_not_hold_publish),
      cmocka_unit_test(test_event_clients_bounded),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
