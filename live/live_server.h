#pragma once
// The live view's HTTP server (cpp-httplib), on threads of its own: `ipamacs run --serve`
// shows a running run (a LiveFeed), `ipamacs view` a finished one (ServedFiles). The same
// page serves both; the endpoints are documented in docs/live_view.md#endpoints:
//
//   GET  /              the page (live/web/, compiled in)
//   GET  /events        Server-Sent Events: `hello` (field names, the run), `rows` batches at
//                       update_hz, `end` (the result) — run mode
//   GET  /api/status    JSON: state, the latest period, the result (run); the files (view)
//   POST /api/stop      the safe stop of SIGINT (run mode; refused for a page of another
//                       origin); answered on its headers, no body needed
//   GET  /files/NAME    an entry of ServedFiles, nothing else (view mode)
//   GET  /lib/…         dygraphs, from the system's libjs-dygraphs
//
// Security: binds to loopback unless told otherwise; a non-loopback bind needs a token, and
// then every request must carry it (?token= or Authorization: Bearer); a Host header that
// names neither the bound address nor localhost is refused (DNS rebinding); the page can stop
// a run, never start or move anything.
//
// The control loop never waits for the server: it writes the feed's ring and returns; each
// event stream reads the ring at its own pace and drops what it missed (counting it).
//
//   LiveServer server(parse_serve_address("127.0.0.1:0"), {}, feed, [] { stop(); });
//   server.start();                    // binds (port 0: an ephemeral one), then serves
//   std::printf("%s\n", server.url().c_str());

#include <atomic>
#include <functional>
#include <memory>
#include <string>

#include "live/live_feed.h"
#include "live/served_files.h"

namespace ipamacs::live {

struct ServeAddress {
  std::string host = "127.0.0.1";
  int port = 0;  ///< 0: an ephemeral port
};

/// "[HOST:]PORT": "8080", "0.0.0.0:8080", "localhost:0", "[::1]:8080". Throws
/// std::invalid_argument saying what was expected.
ServeAddress parse_serve_address(const std::string& text);
/// 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& host);
/// The rule of both modes: an address other than loopback only with a token. Throws
/// std::invalid_argument saying so (the servers' constructors call it; so can a caller that
/// must refuse before it does anything else).
void require_token_off_loopback(const ServeAddress& address, const std::string& token);

struct LiveServerOptions {
  /// Required for a non-loopback host; when set, every request must carry it.
  std::string token;
  double update_hz = 25.0;  ///< event-stream batches per second (on absolute ticks)
  /// Rows per second per client at most (every k-th period; 0: every period). Counters and
  /// events are cumulative in each row, so a thinned stream loses none of them.
  double max_rows_per_s = 250.0;
  /// Where dygraph.min.js lives (empty: $IPAMACS_DYGRAPHS_DIR, else the build's default,
  /// Debian's /usr/share/javascript/dygraphs).
  std::string dygraphs_dir;
};

class LiveServer {
 public:
  /// Run mode: the feed's run; `on_stop` is what POST /api/stop does (the caller's safe stop).
  /// Throws std::invalid_argument for a non-loopback host without a token.
  LiveServer(ServeAddress address, LiveServerOptions options, LiveFeed& feed,
             std::function<void()> on_stop);
  /// View mode: these files.
  LiveServer(ServeAddress address, LiveServerOptions options, const ServedFiles& files);
  ~LiveServer();
  LiveServer(const LiveServer&) = delete;
  LiveServer& operator=(const LiveServer&) = delete;

  /// Binds (throws std::runtime_error naming the address when it cannot) and serves on a
  /// thread of its own.
  void start();
  /// Ends every stream and joins the server's threads. Idempotent.
  void stop();
  /// Run mode, after the feed's result is set: waits until every open event stream has sent
  /// the end (at most timeout_s).
  void drain(double timeout_s);

  int port() const;
  /// The page's address (with the token, if any).
  std::string url() const;
  /// Event streams open now.
  int clients() const;
  /// Rows the event streams could not send because the ring had gone round (all clients).
  long rows_lost() const;

  struct Impl;  // live_server.cpp's

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace ipamacs::live
