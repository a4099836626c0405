#include "live/live_server.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

namespace ipamacs::live {
namespace {
namespace fs = std::filesystem;

controller::PeriodView view_at(double t) {
  controller::PeriodView v;
  v.time_s = t;
  v.pattern = 1;
  v.pattern_count = 3;
  v.pattern_time_s = t - 1.0;
  v.pattern_length_s = 2.0;
  v.modes = {controller::ModeKind::kFormula, controller::ModeKind::kAbsolute,
             controller::ModeKind::kForce};
  v.position_mm = {0.5 * t, 0.0, -1.0};
  v.ideal_mm = {0.5 * t + 1e-3, 0.0, std::nan("")};
  v.force_mn = {0.1, -0.9};
  v.force_ref_mn = {std::nan(""), -1.0};
  v.volts = {0.01, -0.2};
  v.limit_events = 2;
  v.last_limit_axis = 2;
  v.last_limit_kind = controller::LimitKind::kTravel;
  return v;
}

struct RunServer {
  LiveFeed feed{50.0};
  std::atomic<int> stops{0};
  std::unique_ptr<LiveServer> server;
  explicit RunServer(LiveServerOptions o = {}, std::string host = "127.0.0.1") {
    feed.set_run(R"({"patterns_file":"p.txt","total_s":3})");
    ServeAddress a;
    a.host = std::move(host);
    server = std::make_unique<LiveServer>(a, o, feed, [this] { ++stops; });
    server->start();
  }
  httplib::Client client() const { return httplib::Client("127.0.0.1", server->port()); }
};

TEST(ServeAddress, ParsesHostAndPortAndSaysWhatWasExpected) {
  EXPECT_EQ(parse_serve_address("8080").host, "127.0.0.1");
  EXPECT_EQ(parse_serve_address("8080").port, 8080);
  EXPECT_EQ(parse_serve_address("0.0.0.0:0").host, "0.0.0.0");
  EXPECT_EQ(parse_serve_address("[::1]:9000").host, "::1");
  EXPECT_EQ(parse_serve_address("[::1]:9000").port, 9000);
  for (const char* bad : {"", "http", "host:", ":80", "1:2:3", "70000", "localhost:8o8o"}) {
    EXPECT_THROW(parse_serve_address(bad), std::invalid_argument) << bad;
  }
  try {
    parse_serve_address("localhost:x");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("[HOST:]PORT"), std::string::npos);
  }
  EXPECT_TRUE(is_loopback("127.0.0.1"));
  EXPECT_TRUE(is_loopback("127.1.2.3"));
  EXPECT_TRUE(is_loopback("localhost"));
  EXPECT_TRUE(is_loopback("::1"));
  EXPECT_FALSE(is_loopback("0.0.0.0"));
  EXPECT_FALSE(is_loopback("192.168.1.5"));
}

TEST(LiveServer, ANonLoopbackBindNeedsAToken) {
  LiveFeed feed(50.0);
  ServeAddress a{"0.0.0.0", 0};
  EXPECT_THROW(LiveServer(a, {}, feed, [] {}), std::invalid_argument);
  LiveServerOptions o;
  o.token = "t0ken";
  EXPECT_NO_THROW(LiveServer(a, o, feed, [] {}));
}

TEST(LiveServer, StatusIsJsonWithTheLatestPeriodByName) {
  RunServer s;
  auto c = s.client();
  auto r = c.Get("/api/status");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "application/json");
  nlohmann::json j = nlohmann::json::parse(r->body);
  EXPECT_EQ(j["mode"], "run");
  EXPECT_EQ(j["state"], "preparing");
  EXPECT_TRUE(j["last"].is_null());
  EXPECT_EQ(j["run"]["patterns_file"], "p.txt");
  s.feed.period(view_at(1.5));
  j = nlohmann::json::parse(c.Get("/api/status")->body);
  EXPECT_EQ(j["state"], "running");
  EXPECT_EQ(j["rows"], 1);
  EXPECT_DOUBLE_EQ(j["last"]["t"].get<double>(), 1.5);
  EXPECT_DOUBLE_EQ(j["last"]["x"].get<double>(), 0.75);
  EXPECT_TRUE(j["last"]["ideal_z"].is_null());  // NaN → null
  EXPECT_DOUBLE_EQ(j["last"]["normal_ref"].get<double>(), -1.0);
  EXPECT_EQ(j["last"]["mode_z"], 2);
  EXPECT_EQ(j["last"]["limit_what"], 2);  // travel limit
  EXPECT_GT(j["last"]["wall_ms"].get<double>(), 1.6e12);
}

// The event stream: `hello`, `rows` batches (each `data:` a JSON document with every row
// since the last batch), then `end` with the result, and the stream closes.
TEST(LiveServer, EventStreamIsServerSentEventsEndingWithTheResult) {
  LiveServerOptions o;
  o.max_rows_per_s = 0;  // every row
  RunServer s(o);
  for (int n = 0; n < 5; ++n) s.feed.period(view_at(0.02 * n));
  std::string text;
  std::thread ender([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    for (int n = 5; n < 8; ++n) s.feed.period(view_at(0.02 * n));
    s.feed.set_result(R"({"completed":true,"exit_status":0})");
  });
  auto c = s.client();
  c.set_read_timeout(10, 0);
  auto r = c.Get("/events", [&](const char* data, std::size_t n) {
    text.append(data, n);
    return true;
  });
  ender.join();
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->get_header_value("Content-Type"), "text/event-stream");
  // Split into events at blank lines; comments (": idle") carry nothing.
  std::vector<std::pair<std::string, std::string>> events;
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t end = text.find("\n\n", at);
    ASSERT_NE(end, std::string::npos) << "an event without its blank line: " << text.substr(at);
    std::string name, data;
    std::istringstream block(text.substr(at, end - at));
    for (std::string line; std::getline(block, line);) {
      if (line.rfind("event: ", 0) == 0) name = line.substr(7);
      if (line.rfind("data: ", 0) == 0) data += line.substr(6);
    }
    if (!name.empty()) events.emplace_back(name, data);
    at = end + 2;
  }
  ASSERT_GE(events.size(), 3u);
  EXPECT_EQ(events.front().first, "hello");
  const nlohmann::json hello = nlohmann::json::parse(events.front().second);
  EXPECT_EQ(hello["fields"].size(), static_cast<std::size_t>(kFieldCount));
  EXPECT_EQ(hello["fields"][kX], "x");
  EXPECT_EQ(events.back().first, "end");
  EXPECT_EQ(nlohmann::json::parse(events.back().second)["exit_status"], 0);
  std::vector<double> times;
  for (std::size_t i = 1; i + 1 < events.size(); ++i) {
    ASSERT_EQ(events[i].first, "rows");
    const nlohmann::json b = nlohmann::json::parse(events[i].second);
    EXPECT_EQ(b["lost"], 0);
    for (const auto& row : b["rows"]) {
      ASSERT_EQ(row.size(), static_cast<std::size_t>(kFieldCount));
      times.push_back(row[kTime].get<double>());
      EXPECT_DOUBLE_EQ(row[kX].get<double>(), 0.5 * times.back());
      EXPECT_TRUE(row[kIdealZ].is_null());
    }
  }
  ASSERT_EQ(times.size(), 8u);  // every row once, in order
  for (int n = 0; n < 8; ++n) EXPECT_NEAR(times[n], 0.02 * n, 1e-12);
}

TEST(LiveServer, ThinnedStreamsKeepAtMostTheirRateAndTheNewestRow) {
  LiveServerOptions o;
  o.max_rows_per_s = 10;  // one row per 0.1 s bucket
  RunServer s(o);
  for (int n = 0; n < 100; ++n) s.feed.period(view_at(0.01 * n));  // 1 s at 100 Hz
  s.feed.set_result("{}");
  std::string text;
  auto c = s.client();
  c.Get("/events", [&](const char* d, std::size_t n) {
    text.append(d, n);
    return true;
  });
  const std::size_t from = text.find("event: rows\ndata: ");
  ASSERT_NE(from, std::string::npos);
  const std::size_t begin = from + 18;
  const nlohmann::json b =
      nlohmann::json::parse(text.substr(begin, text.find('\n', begin) - begin));
  // Buckets 0 … 9 of 0.1 s, the first row of each, and the newest row (0.99 s).
  ASSERT_EQ(b["rows"].size(), 11u);
  EXPECT_NEAR(b["rows"][1][kTime].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(b["rows"][10][kTime].get<double>(), 0.99, 1e-12);
}

TEST(LiveServer, StopRefusesOtherSitesCallsTheStopOnceAndNotAfterTheEnd) {
  RunServer s;
  auto c = s.client();
  // A form or fetch of another site: the browser names that site in Origin.
  auto r = c.Post("/api/stop", {{"Origin", "https://evil.example"}}, "", "text/plain");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 403);
  const std::string self = "http://127.0.0.1:" + std::to_string(s.server->port());
  EXPECT_EQ(c.Post("/api/stop", {{"Origin", self + ".evil.example"}}, "", "text/plain")->status,
            403);
  EXPECT_EQ(s.stops.load(), 0);
  EXPECT_EQ(c.Get("/api/stop")->status, 404);  // GET never stops anything
  // The page (same origin, its header), a script or curl (no Origin): the stop.
  r = c.Post("/api/stop",
             {{"Origin", self}, {"Host", "127.0.0.1:" + std::to_string(s.server->port())}}, "",
             "text/plain");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(nlohmann::json::parse(r->body)["stopping"], true);
  EXPECT_EQ(s.stops.load(), 1);
  EXPECT_EQ(c.Post("/api/stop", "", "text/plain")->status, 200);
  EXPECT_EQ(c.Post("/api/stop", {{"X-Ipamacs", "stop"}}, "", "text/plain")->status, 200);
  EXPECT_EQ(s.stops.load(), 3);  // each request reaches the stop (a second one only reports)
  EXPECT_EQ(s.feed.stop_requests(), 3);
  s.feed.set_result("{}");
  r = c.Post("/api/stop", "", "text/plain");
  EXPECT_EQ(r->status, 409);
  EXPECT_EQ(s.stops.load(), 3);
}

// `curl -X POST URL/api/stop` sends no body and no Content-Length: the stop must not wait
// for a body (cpp-httplib would read until the client closes).
TEST(LiveServer, AStopWithoutContentLengthIsAnsweredAtOnce) {
  RunServer s;
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(s.server->port()));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  const std::string req = "POST /api/stop HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
  ASSERT_EQ(::send(fd, req.data(), req.size(), 0), static_cast<ssize_t>(req.size()));
  // The answer comes on the headers alone; the client keeps its side open, as curl does.
  timeval tv{30, 0};  // far beyond the answer; the server's own read timeout is 5 s
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  // A server that waits for a body gives up after its read timeout without answering or
  // stopping (what curl saw before): no 200, no stop.
  std::string got;
  char buf[512];
  while (got.find("stopping") == std::string::npos) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
    if (n <= 0) break;
    got.append(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  EXPECT_NE(got.find("HTTP/1.1 200"), std::string::npos) << got;
  EXPECT_EQ(s.stops.load(), 1);
}

TEST(LiveServer, ATokenIsNeededOnEveryRequestByQueryHeaderOrCookie) {
  LiveServerOptions o;
  o.token = "s3cret-token";
  RunServer s(o);
  auto c = s.client();
  for (const char* path : {"/", "/app.js", "/api/status", "/events", "/lib/dygraph.min.js"}) {
    auto r = c.Get(path);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 401) << path;
  }
  EXPECT_EQ(c.Post("/api/stop", "", "text/plain")->status, 401);
  EXPECT_EQ(s.stops.load(), 0);
  EXPECT_EQ(c.Get("/api/status?token=s3cret-tokeN")->status, 401);
  EXPECT_EQ(c.Get("/api/status?token=s3cret")->status, 401);
  auto r = c.Get("/?token=s3cret-token");
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->get_header_value("Set-Cookie").find("ipamacs_token=s3cret-token"),
            std::string::npos);
  EXPECT_NE(r->get_header_value("Set-Cookie").find("SameSite=Strict"), std::string::npos);
  EXPECT_EQ(c.Get("/api/status", {{"Cookie", "a=1; ipamacs_token=s3cret-token"}})->status, 200);
  EXPECT_EQ(c.Get("/api/status", {{"Authorization", "Bearer s3cret-token"}})->status, 200);
  // With a token, the page may be reached by any name (the token is the guard).
  EXPECT_EQ(c.Get("/api/status?token=s3cret-token", {{"Host", "lab-pc:1"}})->status, 200);
}

TEST(LiveServer, WithoutATokenOnlyLoopbackHostNamesAreServed) {
  RunServer s;
  auto c = s.client();
  EXPECT_EQ(c.Get("/api/status", {{"Host", "evil.example:80"}})->status, 403);
  EXPECT_EQ(c.Get("/api/status", {{"Host", "localhost:1234"}})->status, 200);
  EXPECT_EQ(c.Get("/api/status", {{"Host", "[::1]:1234"}})->status, 200);
}

TEST(LiveServer, ThePageAndItsScriptAreServed) {
  RunServer s;
  auto c = s.client();
  auto r = c.Get("/");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("<script src=\"app.js\">"), std::string::npos);
  r = c.Get("/app.js");
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->body.find("EventSource"), std::string::npos);
  EXPECT_EQ(c.Get("/style.css")->status, 200);
  EXPECT_EQ(c.Get("/nothing.js")->status, 404);
}

// ---- view mode ----

struct ViewTree {
  fs::path dir =
      fs::temp_directory_path() / ("ipamacs_view_" + std::to_string(::getpid()) + "_" +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  ViewTree() {
    fs::remove_all(dir);
    fs::create_directories(dir / "out" / "sub");
    write(dir / "secret.txt", "not for the browser");
    write(dir / "out" / "wedge_grid.csv", "force_mn,offset_pct\n1,5.2\n");
    write(dir / "out" / "sub" / "run.tsv", "0\t0\t0\t0\t0\t0\t0\t0\t0\n");
    fs::create_symlink(dir / "secret.txt", dir / "out" / "link.txt");
    fs::create_directory_symlink(dir, dir / "out" / "up");
    write(dir / "fit.json", "{}");
    write(dir / "fit.png.1.tsv", "# t\tmeasured\n0\t1\n");
    write(dir / "fitted.toml", "a = 1\n");
  }
  ~ViewTree() { fs::remove_all(dir); }
  static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
};

TEST(ServedFiles, AFolderListsItsFilesButNoLinkOutOfIt) {
  ViewTree t;
  ServedFiles f((t.dir / "out").string());
  std::vector<std::string> names;
  for (const auto& e : f.entries()) names.push_back(e.name);
  EXPECT_EQ(names, (std::vector<std::string>{"sub/run.tsv", "wedge_grid.csv"}));
  EXPECT_TRUE(f.resolve("wedge_grid.csv"));
  EXPECT_FALSE(f.resolve("link.txt"));
  EXPECT_FALSE(f.resolve("../secret.txt"));
  EXPECT_FALSE(f.resolve("up/secret.txt"));
}

TEST(ServedFiles, AFileBringsOnlyTheFilesNamedAfterIt) {
  ViewTree t;
  ServedFiles f((t.dir / "fit.json").string());
  std::vector<std::string> names;
  for (const auto& e : f.entries()) names.push_back(e.name);
  EXPECT_EQ(names, (std::vector<std::string>{"fit.json", "fit.png.1.tsv"}));  // not fitted.toml
  EXPECT_EQ(f.primary(), "fit.json");
  EXPECT_THROW(ServedFiles((t.dir / "absent").string()), std::runtime_error);
}

TEST(LiveServer, AViewerServesItsFilesAndNothingOutsideThem) {
  ViewTree t;
  ServedFiles files((t.dir / "out").string());
  LiveServer server({"127.0.0.1", 0}, {}, files);
  server.start();
  httplib::Client c("127.0.0.1", server.port());
  auto r = c.Get("/api/status");
  ASSERT_TRUE(r);
  const nlohmann::json j = nlohmann::json::parse(r->body);
  EXPECT_EQ(j["mode"], "view");
  EXPECT_EQ(j["files"].size(), 2u);
  r = c.Get("/files/wedge_grid.csv");
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body, "force_mn,offset_pct\n1,5.2\n");
  EXPECT_EQ(c.Get("/files/sub/run.tsv")->status, 200);
  for (const char* path :
       {"/files/../secret.txt", "/files/%2e%2e/secret.txt", "/files/..%2fsecret.txt",
        "/files/link.txt", "/files/up/secret.txt", "/files//etc/passwd",
        "/files/sub/../../secret.txt", "/../secret.txt", "/secret.txt", "/files/%2Fetc%2Fpasswd"}) {
    auto bad = c.Get(path);
    ASSERT_TRUE(bad) << path;
    EXPECT_NE(bad->status, 200) << path;
    EXPECT_EQ(bad->body.find("not for the browser"), std::string::npos) << path;
  }
  EXPECT_EQ(c.Post("/api/stop", {{"X-Ipamacs", "stop"}}, "", "text/plain")->status, 404);
  EXPECT_EQ(c.Get("/events")->status, 404);
}

}  // namespace
}  // namespace ipamacs::live
