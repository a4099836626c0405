#include "live/live_server.h"

#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <thread>

#include "core/input_file.h"
#include "core/text_out.h"
#include "live/web_assets.h"

#ifndef IPAMACS_DYGRAPHS_DIR
#define IPAMACS_DYGRAPHS_DIR "/usr/share/javascript/dygraphs"
#endif

namespace ipamacs::live {
namespace {

using httplib::DataSink;
using httplib::Request;
using httplib::Response;
using Handled = httplib::Server::HandlerResponse;

constexpr std::uintmax_t kMaxFileBytes = 256u << 20;

// Whole-string compare in time independent of where the strings differ.
bool same_token(const std::string& given, const std::string& token) {
  if (given.size() != token.size() || token.empty()) return false;
  unsigned diff = 0;
  for (std::size_t i = 0; i < token.size(); ++i) {
    diff |= static_cast<unsigned char>(given[i]) ^ static_cast<unsigned char>(token[i]);
  }
  return diff == 0;
}

std::string host_of(const std::string& host_header) {
  if (!host_header.empty() && host_header.front() == '[') {
    const auto close = host_header.find(']');
    return close == std::string::npos ? host_header : host_header.substr(1, close - 1);
  }
  return host_header.substr(0, host_header.find(':'));
}

// The value of cookie `name` in a Cookie header ("" when absent).
std::string cookie(const std::string& header, const std::string& name) {
  std::size_t at = 0;
  while (at < header.size()) {
    const std::size_t end = std::min(header.find(';', at), header.size());
    std::size_t k = at;
    while (k < end && header[k] == ' ') ++k;
    const std::size_t eq = header.find('=', k);
    if (eq < end && header.compare(k, eq - k, name) == 0)
      return header.substr(eq + 1, end - eq - 1);
    at = end + 1;
  }
  return "";
}

const char* content_type(const std::string& name) {
  const auto ends = [&](const char* ext) {
    const std::string e(ext);
    return name.size() >= e.size() && name.compare(name.size() - e.size(), e.size(), e) == 0;
  };
  if (ends(".json")) return "application/json";
  if (ends(".png")) return "image/png";
  if (ends(".svg")) return "image/svg+xml";
  if (ends(".js")) return "text/javascript";
  if (ends(".css")) return "text/css";
  if (ends(".html")) return "text/html; charset=utf-8";
  return "text/plain; charset=utf-8";
}

// A file the server sends, read as every ipamacs reader reads (core/input_file.h: regular
// files only, bounded); false with nothing read otherwise.
bool read_file(const std::string& path, std::string& out) {
  try {
    out = core::read_input_file(path, {kMaxFileBytes, "file to serve"});
    return true;
  } catch (const core::InputFileError&) {
    return false;
  }
}

// A row's field in the event stream: "%.{digits}g", or "%.1f" for the wall-clock stamp
// (core/text_out.h's writers); NaN and infinities as null.
void put_number(std::string& out, double v, bool wall_ms) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[40];
  const char* end = wall_ms ? core::put_fixed(buf, buf + sizeof buf, v, 1)
                            : core::put_general(buf, buf + sizeof buf, v, 7);
  if (end) out.append(buf, static_cast<std::size_t>(end - buf));
}

// A stop request from this server's own page, a script or curl — not a page of another site.
// Browsers send Origin with every cross-origin POST (a form or a fetch of another site): it
// must then name this server as the Host header does. X-Ipamacs: stop (the page sends it) is
// accepted as it is: another site cannot send that header without a CORS preflight, which
// this server never grants. A request without Origin is not a browser's cross-site one.
bool same_origin(const Request& req) {
  if (req.get_header_value("X-Ipamacs") == "stop") return true;
  if (!req.has_header("Origin")) return true;
  return req.get_header_value("Origin") == "http://" + req.get_header_value("Host");
}

// One client's event stream.
struct Stream {
  std::uint64_t next = 0;  // the next ring record to look at
  long bucket = -1;        // thinning: the last 1/rate bucket sent
  double rate = 0;         // rows/s (0: all)
  bool hello = false;
  int idle_ticks = 0;
  std::chrono::steady_clock::time_point next_tick{};  // when the next batch goes
};

}  // namespace

ServeAddress parse_serve_address(const std::string& text) {
  const std::string expected =
      "--serve: expected [HOST:]PORT (e.g. 8080, 127.0.0.1:8080, 0.0.0.0:0), got '" + text + "'";
  ServeAddress a;
  std::string port = text;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find("]:");
    if (close == std::string::npos) throw std::invalid_argument(expected);
    a.host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else if (const auto colon = text.rfind(':'); colon != std::string::npos) {
    a.host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (a.host.empty() || a.host.find(':') != std::string::npos) {
      throw std::invalid_argument(expected);
    }
  }
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    throw std::invalid_argument(expected);
  }
  a.port = std::stoi(port);
  if (a.port > 65535) throw std::invalid_argument(expected + ": a port is 0 … 65535");
  return a;
}

bool is_loopback(const std::string& host) {
  return host == "localhost" || host == "::1" || host.rfind("127.", 0) == 0;
}

void require_token_off_loopback(const ServeAddress& address, const std::string& token) {
  if (!is_loopback(address.host) && token.empty()) {
    throw std::invalid_argument("--serve " + address.host + ":" + std::to_string(address.port) +
                                " is not a loopback address: give --serve-token TOKEN (every "
                                "request must then carry it)");
  }
}

struct LiveServer::Impl {
  ServeAddress address;
  LiveServerOptions options;
  LiveFeed* feed = nullptr;
  std::function<void()> on_stop;
  const ServedFiles* files = nullptr;
  httplib::Server server;
  std::thread thread;
  int port = -1;
  std::atomic<bool> stopping{false};
  std::atomic<int> clients{0};
  std::atomic<long> lost{0};

  std::string dygraphs_dir() const {
    if (!options.dygraphs_dir.empty()) return options.dygraphs_dir;
    if (const char* env = std::getenv("IPAMACS_DYGRAPHS_DIR"); env && *env) return env;
    return IPAMACS_DYGRAPHS_DIR;
  }

  bool authorised(const Request& req, Response& res) const {
    if (options.token.empty()) {
      // Loopback only: a page of another site that rebinds its name to 127.0.0.1 sends its
      // own name as Host.
      if (!is_loopback(host_of(req.get_header_value("Host")))) {
        res.status = 403;
        res.set_content("ipamacs: Host must be a loopback name (127.0.0.1, localhost, [::1])\n",
                        "text/plain");
        return false;
      }
      return true;
    }
    // The token: ?token= (the page's address), Authorization: Bearer, or the cookie the
    // first authorised request sets (so the page's scripts and styles carry it too).
    std::string given = req.has_param("token") ? req.get_param_value("token") : "";
    const std::string auth = req.get_header_value("Authorization");
    if (given.empty() && auth.rfind("Bearer ", 0) == 0) given = auth.substr(7);
    if (given.empty()) given = cookie(req.get_header_value("Cookie"), "ipamacs_token");
    if (!same_token(given, options.token)) {
      res.status = 401;
      res.set_content("ipamacs: this server needs its token (?token=… or Authorization: Bearer)\n",
                      "text/plain");
      return false;
    }
    res.set_header("Set-Cookie",
                   "ipamacs_token=" + options.token + "; Path=/; HttpOnly; SameSite=Strict");
    return true;
  }

  std::string hello_json() const {
    nlohmann::json j;
    j["fields"] = field_names();
    j["frequency_hz"] = feed->frequency_hz();
    j["run"] = nlohmann::json::parse(feed->run_json(), nullptr, false);
    j["update_hz"] = options.update_hz;
    return j.dump();
  }

  bool send(DataSink& sink, const std::string& text) const {
    return sink.is_writable() && sink.write(text.data(), text.size());
  }

  // One batch of the event stream: called again by the server as long as it returns true.
  bool pump(Stream& st, DataSink& sink) {
    if (!st.hello) {
      st.hello = true;
      return send(sink, "retry: 2000\nevent: hello\ndata: " + hello_json() + "\n\n");
    }
    // Batches on absolute ticks, so the stream keeps update_hz on average whatever a batch
    // costs; a stream that fell behind (a slow client) starts its ticks afresh.
    const auto tick = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / std::max(options.update_hz, 1.0)));
    const auto now = std::chrono::steady_clock::now();
    st.next_tick = st.next_tick + tick < now ? now + tick : st.next_tick + tick;
    while (std::chrono::steady_clock::now() < st.next_tick) {
      if (stopping.load()) return false;
      std::this_thread::sleep_for(std::min<std::chrono::steady_clock::duration>(
          std::chrono::milliseconds(5), st.next_tick - std::chrono::steady_clock::now()));
    }
    const bool ended = feed->state() == RunState::kEnded;  // before the rows: none missed
    const LiveFeed::Ring& ring = feed->ring();
    const std::uint64_t w = ring.written();
    std::string out = "event: rows\ndata: {\"rows\":[";
    const std::size_t head = out.size();
    long lost_now = 0;
    LiveFeed::Ring::Record r{};
    if (st.next < ring.oldest()) {
      lost_now += static_cast<long>(ring.oldest() - st.next);
      st.next = ring.oldest();
    }
    for (; st.next < w; ++st.next) {
      const ReadResult got = ring.read(st.next, r);
      if (got == ReadResult::kNotYet) break;
      if (got == ReadResult::kOverwritten) {
        ++lost_now;
        continue;
      }
      if (st.rate > 0 && st.next + 1 < w) {  // thin to `rate`; the newest row always goes
        const long bucket = static_cast<long>(std::floor(r[kTime] * st.rate));
        if (bucket == st.bucket) continue;
        st.bucket = bucket;
      }
      if (out.size() > head) out += ',';
      out += '[';
      for (std::size_t k = 0; k < kFieldCount; ++k) {
        if (k) out += ',';
        put_number(out, r[k], k == kWallMs);
      }
      out += ']';
    }
    if (lost_now) lost.fetch_add(lost_now);
    if (out.size() > head || lost_now) {
      st.idle_ticks = 0;
      out += "],\"lost\":" + std::to_string(lost_now) + ",\"state\":\"" +
             run_state_name(feed->state()) + "\"}\n\n";
      if (!send(sink, out)) return false;
    } else if (++st.idle_ticks >= options.update_hz) {  // a comment a second keeps proxies open
      st.idle_ticks = 0;
      if (!send(sink, ": idle\n\n")) return false;
    }
    if (ended && st.next >= w) {
      send(sink, "event: end\ndata: " + feed->result_json() + "\n\n");
      sink.done();
    }
    return true;
  }

  void routes() {
    server.set_pre_routing_handler([this](const Request& req, Response& res) {
      res.set_header("X-Content-Type-Options", "nosniff");
      res.set_header("Cache-Control", "no-store");
      return authorised(req, res) ? Handled::Unhandled : Handled::Handled;
    });
    server.Get("/", [](const Request&, Response& res) {
      const WebAsset* a = find_web_asset("index.html");
      res.set_content(a->text, a->type);
    });
    server.Get(R"(/(app\.js|style\.css))", [](const Request& req, Response& res) {
      const WebAsset* a = find_web_asset(req.matches[1]);
      if (!a) {
        res.status = 404;
        return;
      }
      res.set_content(a->text, a->type);
    });
    server.Get(
        R"(/lib/(dygraph\.min\.js|dygraph\.min\.css))", [this](const Request& req, Response& res) {
          const std::string path = dygraphs_dir() + "/" + std::string(req.matches[1]);
          std::string body;
          if (!read_file(path, body)) {
            res.status = 404;
            res.set_content("ipamacs: dygraphs not found at " + path +
                                " (apt-get install libjs-dygraphs, or set IPAMACS_DYGRAPHS_DIR)\n",
                            "text/plain");
            return;
          }
          res.set_content(body, content_type(path));
        });
    server.Get("/api/status", [this](const Request&, Response& res) {
      if (feed) {
        res.set_content(feed->status_json(), "application/json");
        return;
      }
      nlohmann::json j;
      j["mode"] = "view";
      j["path"] = files->path();
      j["folder"] = files->is_folder();
      j["primary"] = files->primary();
      nlohmann::json list = nlohmann::json::array();
      for (const ServedFiles::Entry& e : files->entries()) {
        list.push_back({{"name", e.name}, {"size", e.size}});
      }
      j["files"] = list;
      res.set_content(j.dump(), "application/json");
    });
    // With a content reader that is never called: the stop acts on the headers alone, so a
    // POST without a body or Content-Length (`curl -X POST …/api/stop`) is answered at once
    // instead of after the read timeout. The connection closes after it (its body unread).
    server.Post("/api/stop", [this](const Request& req, Response& res,
                                    const httplib::ContentReader&) {
      res.set_header("Connection", "close");
      if (!feed) {
        res.status = 404;
        res.set_content("{\"error\":\"nothing runs here: this is a viewer\"}", "application/json");
        return;
      }
      if (!same_origin(req)) {
        res.status = 403;
        res.set_content("{\"error\":\"a page of another origin cannot stop this run\"}",
                        "application/json");
        return;
      }
      if (feed->state() == RunState::kEnded) {
        res.status = 409;
        res.set_content("{\"stopping\":false,\"why\":\"the run has ended\"}", "application/json");
        return;
      }
      feed->count_stop_request();
      if (on_stop) on_stop();
      res.set_content("{\"stopping\":true}", "application/json");
    });
    server.Get("/events", [this](const Request& req, Response& res) {
      if (!feed) {
        res.status = 404;
        return;
      }
      auto st = std::make_shared<Stream>();
      st->next = feed->ring().oldest();
      st->rate = options.max_rows_per_s;
      if (req.has_param("rate"))
        st->rate = std::max(0.0, std::atof(req.get_param_value("rate").c_str()));
      ++clients;
      res.set_header("X-Accel-Buffering", "no");
      res.set_chunked_content_provider(
          "text/event-stream", [this, st](std::size_t, DataSink& sink) { return pump(*st, sink); },
          [this](bool) { --clients; });
    });
    server.Get(R"(/files/(.+))", [this](const Request& req, Response& res) {
      const std::optional<std::string> path = files ? files->resolve(req.matches[1]) : std::nullopt;
      std::string body;
      if (!path) {
        res.status = 404;
        res.set_content("ipamacs: not a file of this view\n", "text/plain");
        return;
      }
      if (!read_file(*path, body)) {
        res.status = 500;
        res.set_content("ipamacs: cannot read " + std::string(req.matches[1]) + "\n", "text/plain");
        return;
      }
      res.set_content(body, content_type(*path));
    });
  }
};

namespace {

// Both modes: a non-loopback address only with a token.
std::unique_ptr<LiveServer::Impl> make_impl(ServeAddress address, LiveServerOptions options) {
  require_token_off_loopback(address, options.token);
  auto m = std::make_unique<LiveServer::Impl>();
  m->address = std::move(address);
  m->options = std::move(options);
  return m;
}

}  // namespace

LiveServer::LiveServer(ServeAddress address, LiveServerOptions options, LiveFeed& feed,
                       std::function<void()> on_stop)
    : impl_(make_impl(std::move(address), std::move(options))) {
  impl_->feed = &feed;
  impl_->on_stop = std::move(on_stop);
  impl_->routes();
}

LiveServer::LiveServer(ServeAddress address, LiveServerOptions options, const ServedFiles& files)
    : impl_(make_impl(std::move(address), std::move(options))) {
  impl_->files = &files;
  impl_->routes();
}

LiveServer::~LiveServer() { stop(); }

void LiveServer::start() {
  Impl& m = *impl_;
  const std::string host = m.address.host == "localhost" ? "127.0.0.1" : m.address.host;
  m.port = m.address.port == 0
               ? m.server.bind_to_any_port(host)
               : (m.server.bind_to_port(host, m.address.port) ? m.address.port : -1);
  if (m.port <= 0) {
    throw std::runtime_error("--serve: cannot listen on " + m.address.host + ":" +
                             std::to_string(m.address.port) +
                             " (port in use, or not an address of this machine; port 0 "
                             "takes a free one)");
  }
  m.thread = std::thread([&m] { m.server.listen_after_bind(); });
}

void LiveServer::stop() {
  Impl& m = *impl_;
  m.stopping.store(true);
  if (m.thread.joinable()) {
    m.server.stop();
    m.thread.join();
  }
}

void LiveServer::drain(double timeout_s) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (impl_->clients.load() > 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

int LiveServer::port() const { return impl_->port; }

std::string LiveServer::url() const {
  const std::string& h = impl_->address.host;
  const std::string host = h == "0.0.0.0"                     ? "127.0.0.1"
                           : h.find(':') != std::string::npos ? "[" + h + "]"
                                                              : h;
  std::string u = "http://" + host + ":" + std::to_string(impl_->port) + "/";
  if (!impl_->options.token.empty()) u += "?token=" + impl_->options.token;
  return u;
}

int LiveServer::clients() const { return impl_->clients.load(); }
long LiveServer::rows_lost() const { return impl_->lost.load(); }

}  // namespace ipamacs::live
