// Round trip of one GCS query to the emulator (issue 7's benchmark), the figure that bounds
// how fast a control loop can run over GCS: `POS? 1` over loopback TCP and over a pty, each
// query timed on its own (median and p99 in µs). Baseline in the same run: the same client
// against a trivial echo server on loopback TCP (the link and thread wake-ups without the
// emulator's parsing and model stepping). And one control period of a GcsAxis: POS? plus a
// changed velocity (one write, its ERR? read with the next POS?).
// Run: build/release/bench/gcs_bench   (figures are per query, one client, machine otherwise idle)
#include <benchmark/benchmark.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "bench/verdict_reporter.h"
#include "hw/gcs/gcs_axis.h"
#include "hw/gcs/gcs_client.h"
#include "hw/gcs/gcs_emulator.h"

namespace {

using namespace ipamacs;
using Clock = std::chrono::steady_clock;

hw::GcsEmulatorOptions ready_rig() {
  hw::GcsEmulatorOptions o = hw::emulator_options_for_rig(model::default_rig_params());
  o.power_on_ready = true;
  return o;
}

// Times each call of `query` and reports the median and p99 [µs].
template <typename Fn>
void time_each(benchmark::State& state, Fn query) {
  std::vector<double> us;
  us.reserve(static_cast<std::size_t>(state.max_iterations));
  for (auto _ : state) {
    const auto t0 = Clock::now();
    query();
    us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  std::sort(us.begin(), us.end());
  const auto at = [&](double q) {
    return us[std::min(us.size() - 1,
                       static_cast<std::size_t>(q * static_cast<double>(us.size())))];
  };
  state.counters["median_us"] = at(0.5);
  state.counters["p99_us"] = at(0.99);
  state.counters["max_us"] = us.back();
}

void BM_PosQueryTcp(benchmark::State& state) {
  hw::GcsEmulator emu(ready_rig());
  auto gcs = hw::GcsClient::open("127.0.0.1:" + std::to_string(emu.listen_tcp("127.0.0.1", 0)));
  double sum = 0;
  time_each(state, [&] { sum += gcs->query_double("POS? 1", "1"); });
  benchmark::DoNotOptimize(sum);
}

void BM_PosQueryPty(benchmark::State& state) {
  hw::GcsEmulator emu(ready_rig());
  auto gcs = hw::GcsClient::open(emu.open_pty());
  double sum = 0;
  time_each(state, [&] { sum += gcs->query_double("POS? 1", "1"); });
  benchmark::DoNotOptimize(sum);
}

// A loopback server that echoes each line back as its answer: the same client, no GCS work.
class EchoServer {
 public:
  EchoServer() {
    listen_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(listen_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    ::listen(listen_, 1);
    socklen_t len = sizeof a;
    ::getsockname(listen_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] {
      const int fd = ::accept(listen_, nullptr, nullptr);
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      char buf[4096];
      for (;;) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n <= 0 || ::write(fd, buf, static_cast<std::size_t>(n)) != n) break;
      }
      ::close(fd);
    });
  }
  ~EchoServer() {
    thread_.join();
    ::close(listen_);
  }
  int port() const { return port_; }

 private:
  int listen_ = -1, port_ = 0;
  std::thread thread_;
};

void BM_EchoBaselineTcp(benchmark::State& state) {
  EchoServer echo;
  {
    auto client = hw::GcsClient::open("127.0.0.1:" + std::to_string(echo.port()));
    std::size_t n = 0;
    time_each(state, [&] { n += client->query("POS? 1").size(); });
    benchmark::DoNotOptimize(n);
  }  // the client closes: the echo thread ends
}

// One control period of a GcsAxis on the emulated X stage: position_mm() (POS?) and a
// changed set_velocity() (VEL + MOV + ERR?, collected by the next POS?).
void BM_AxisPeriodTcp(benchmark::State& state) {
  hw::GcsEmulator emu(ready_rig());
  auto gcs = hw::GcsClient::open("127.0.0.1:" + std::to_string(emu.listen_tcp("127.0.0.1", 0)));
  hw::GcsAxis axis(gcs, hw::GcsAxisOptions{});
  long k = 0;
  double sum = 0;
  time_each(state, [&] {
    sum += axis.position_mm();
    axis.set_velocity((k++ % 2 == 0) ? 0.5 : -0.5, 200.0, 200.0);  // tiny dither around 0
  });
  axis.stop(200.0);
  benchmark::DoNotOptimize(sum);
}

BENCHMARK(BM_PosQueryTcp)->Iterations(2000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PosQueryPty)->Iterations(2000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EchoBaselineTcp)->Iterations(2000)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AxisPeriodTcp)->Iterations(2000)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  return ipamacs::bench::run_with_verdicts(
      argc, argv,
      {{"BM_PosQueryTcp", "POS? round trip to the emulator, TCP, median [us]", 0, "median_us"},
       {"BM_PosQueryTcp", "POS? round trip to the emulator, TCP, p99 [us]", 0, "p99_us"},
       {"BM_PosQueryPty", "POS? round trip to the emulator, pty, median [us]", 0, "median_us"},
       {"BM_PosQueryPty", "POS? round trip to the emulator, pty, p99 [us]", 0, "p99_us"},
       {"BM_EchoBaselineTcp", "baseline: echo server, TCP, median [us]", 0, "median_us"},
       {"BM_EchoBaselineTcp", "baseline: echo server, TCP, p99 [us]", 0, "p99_us"},
       {"BM_AxisPeriodTcp", "GcsAxis period (POS? + velocity), TCP, median [us]", 0, "median_us"},
       {"BM_AxisPeriodTcp", "GcsAxis period (POS? + velocity), TCP, p99 [us]", 0, "p99_us"}});
}
