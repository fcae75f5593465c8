// The transport's own speed, as the reference for the lock-step HIL (scripts/hil_throughput.sh):
// a plain LCM udpm ping-pong between two processes, written the way an LCM user writes it
// (lcm::LCM::publish and handle(), no project code on the path), with the HIL's own messages: the
// pinger publishes a measurement_t, the echo answers each with a command_t for the same sample, the
// pinger waits for that answer before it sends the next one. One round trip = one lock-step HIL step
// minus the plant's and the controller's computation.
//
// --path lcm (default): LCM's own receive path, which hands every datagram from its receive thread
// to handle() through a pipe (two thread wake-ups per direction). --path raw: the project's own
// receive and send paths (io_drivers/lcm/udpm_receiver.hpp, udpm_sender.hpp) on the same messages:
// one wake-up per direction, the floor of any exchange over this transport.
//
//   bench_lcm_pingpong [--count N] [--cpu C|none] [--echo-cpu C|none] [--url udpm://...] [--warmup N]
//                      [--path lcm|raw]
// --cpu pins both processes (default CPU 0: both on one core, like the lock-step placement);
// --echo-cpu pins the echo elsewhere.
//
// Run it inside scripts/netns.sh (multicast on loopback, ttl=0). Prints one line:
//   pingpong round_trips=N wall_s=S round_trips_per_s=R rtt_us p50=.. p99=.. p999=.. max=..
// Exit 0, or 1 if the echo stopped answering (a lost datagram: 1 s without an answer), 2 on bad
// arguments.
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <lcm/lcm-cpp.hpp>
#include <svoc_lcm/command_t.hpp>
#include <svoc_lcm/measurement_t.hpp>

#include "io_drivers/lcm/lcm_url.hpp"
#include "io_drivers/lcm/udpm_receiver.hpp"
#include "io_drivers/lcm/udpm_sender.hpp"
#include "rt_app/runtime/histogram.hpp"
#include "rt_app/runtime/monotonic.hpp"

namespace {

constexpr const char* kPing = "SVOC_PINGPONG_MEAS";
constexpr const char* kPong = "SVOC_PINGPONG_CMD";

struct Args {
  long count = 100000;
  long warmup = 1000;
  int cpu = 0;        // -1: no pinning
  int echo_cpu = -2;  // -2: the same as cpu
  std::string url = "udpm://239.255.76.67:7669?ttl=0";
  bool raw = false;
};

bool ParseArgs(int argc, char** argv, Args* a) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) return false;
    const std::string v = argv[++i];
    char* end = nullptr;
    if (k == "--count" || k == "--warmup") {
      const long n = std::strtol(v.c_str(), &end, 10);
      if (*end || n < (k == "--count" ? 1 : 0) || n > 100000000) return false;
      (k == "--count" ? a->count : a->warmup) = n;
    } else if (k == "--cpu" || k == "--echo-cpu") {
      int& cpu = k == "--cpu" ? a->cpu : a->echo_cpu;
      cpu = v == "none" ? -1 : static_cast<int>(std::strtol(v.c_str(), &end, 10));
      if (v != "none" && (*end || cpu < 0 || cpu >= CPU_SETSIZE)) return false;
    } else if (k == "--url") {
      a->url = v;
    } else if (k == "--path") {
      if (v != "lcm" && v != "raw") return false;
      a->raw = v == "raw";
    } else {
      return false;
    }
  }
  return true;
}

void Pin(int cpu) {
  if (cpu < 0) return;
  cpu_set_t s;
  CPU_ZERO(&s);
  CPU_SET(cpu, &s);
  if (sched_setaffinity(0, sizeof s, &s) != 0) std::perror("bench_lcm_pingpong: sched_setaffinity");
}

// The echo: answers every measurement_t with a command_t for its sample; sample -1 ends it.
struct Echoer {
  lcm::LCM* bus;
  bool done = false;
  svoc_lcm::command_t c{};
  void OnMeasurement(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::measurement_t* m) {
    if (m->sample < 0) {
      done = true;
      return;
    }
    c.seq = m->seq;
    c.sample = m->sample;
    c.t_s = m->t_s;
    for (int i = 0; i < 3; ++i) c.v_inv_ref_v[i] = m->v_pcc_v[i];
    c.gates_enabled = true;
    bus->publish(kPong, &c);
  }
};

int Echo(const Args& a) {
  lcm::LCM bus(a.url);
  if (!bus.good()) return 1;
  Echoer e{&bus};
  bus.subscribe(kPing, &Echoer::OnMeasurement, &e);
  while (!e.done) {
    if (bus.handleTimeout(5000) <= 0) return 1;  // the pinger is gone
  }
  return 0;
}

// The same two ends on the project's receive and send paths.
struct RawBus {
  svoc::io::UdpmReceiver rx;
  svoc::io::UdpmSender tx;
  explicit RawBus(const svoc::io::LcmUrl& u) : rx(u), tx(u) {}
  bool Open() {
    std::string e;
    if (rx.Open(&e) && tx.Open(&e)) return true;
    std::fprintf(stderr, "bench_lcm_pingpong: %s\n", e.c_str());
    return false;
  }
};

// Waits for a datagram and handles what came; false on a timeout. (A datagram on a channel this end
// does not handle, such as its own message looped back, is not a timeout.)
bool WaitAny(svoc::io::UdpmReceiver& rx, int timeout_ms) {
  pollfd p{rx.fd(), POLLIN, 0};
  if (::poll(&p, 1, timeout_ms) <= 0) return false;
  rx.Poll();
  return true;
}

int RawEcho(const svoc::io::LcmUrl& u) {
  RawBus bus(u);
  if (!bus.Open()) return 1;
  bool done = false;
  svoc_lcm::command_t c{};
  bus.rx.Subscribe(kPing, [&](const std::uint8_t* d, std::size_t n, std::string_view) {
    svoc_lcm::measurement_t m{};
    if (m.decode(d, 0, static_cast<int>(n)) < 0) return;
    if (m.sample < 0) {
      done = true;
      return;
    }
    c.seq = m.seq;
    c.sample = m.sample;
    c.t_s = m.t_s;
    c.gates_enabled = true;
    bus.tx.Publish(kPong, c);
  });
  while (!done) {
    if (!WaitAny(bus.rx, 5000)) return 1;
  }
  return 0;
}

struct RawPinger {
  RawBus bus;
  std::int64_t answered = -1;
  svoc_lcm::measurement_t m{};
  explicit RawPinger(const svoc::io::LcmUrl& u) : bus(u) {
    bus.rx.Subscribe(kPong, [this](const std::uint8_t* d, std::size_t n, std::string_view) {
      svoc_lcm::command_t c{};
      if (c.decode(d, 0, static_cast<int>(n)) >= 0) answered = c.sample;
    });
  }
  bool good() { return bus.Open(); }
  void Publish() { bus.tx.Publish(kPing, m); }
  bool Handle() { return WaitAny(bus.rx, 1000); }
};

struct Pinger {
  lcm::LCM bus;
  std::int64_t answered = -1;
  svoc_lcm::measurement_t m{};
  explicit Pinger(const std::string& url) : bus(url) { bus.subscribe(kPong, &Pinger::OnCommand, this); }
  void OnCommand(const lcm::ReceiveBuffer*, const std::string&, const svoc_lcm::command_t* c) { answered = c->sample; }
  bool good() { return bus.good(); }
  void Publish() { bus.publish(kPing, &m); }
  bool Handle() { return bus.handleTimeout(1000) > 0; }
};

// One round trip for sample k; false if no answer came within 1 s.
template <class P>
bool RoundTrip(P& p, std::int64_t k) {
  p.m.seq = k;
  p.m.sample = k;
  p.m.t_s = static_cast<double>(k) * 50e-6;
  p.Publish();
  while (p.answered != k) {
    if (!p.Handle()) return false;
  }
  return true;
}

double Us(std::int64_t ns) { return static_cast<double>(ns) / 1e3; }

template <class P>
int Ping(P& p, const Args& a) {
  if (!p.good()) return 1;
  // The echo subscribes after the fork: repeat the first message until it answers.
  bool up = false;
  for (int tries = 0; tries < 50 && !up; ++tries) up = RoundTrip(p, 0);
  if (!up) return 1;
  for (long k = 1; k <= a.warmup; ++k) {
    if (!RoundTrip(p, k)) return 1;
  }
  svoc::rt::LatencyHistogram h;
  const auto t0 = std::chrono::steady_clock::now();
  for (long k = 0; k < a.count; ++k) {
    const std::int64_t s = svoc::rt::MonotonicNs();
    if (!RoundTrip(p, a.warmup + 1 + k)) {
      std::fprintf(stderr, "bench_lcm_pingpong: no answer to round trip %ld (lost datagram)\n", k);
      return 1;
    }
    h.Add(svoc::rt::MonotonicNs() - s);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  p.m.sample = -1;
  for (int i = 0; i < 3; ++i) p.Publish();  // the echo's end (udp: repeated)
  std::printf("pingpong path=%s round_trips=%ld wall_s=%.3f round_trips_per_s=%.0f rtt_us p50=%.1f p99=%.1f p999=%.1f max=%.1f\n",
              a.raw ? "raw" : "lcm", a.count, wall, static_cast<double>(a.count) / wall, Us(h.PercentileNs(0.5)), Us(h.PercentileNs(0.99)),
              Us(h.PercentileNs(0.999)), Us(h.max_ns()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (!ParseArgs(argc, argv, &a)) {
    std::fprintf(stderr,
                 "usage: bench_lcm_pingpong [--count 1..1e8] [--warmup 0..1e8] [--cpu C|none] [--echo-cpu C|none] "
                 "[--url udpm://...] [--path lcm|raw]\n");
    return 2;
  }
  svoc::io::LcmUrl url;
  std::string why;
  if (!svoc::io::ParseLcmUrl(a.url, &url, &why) || !url.network()) {
    std::fprintf(stderr, "bench_lcm_pingpong: --url %s: %s\n", a.url.c_str(), why.empty() ? "not udpm" : why.c_str());
    return 2;
  }
  a.url = url.text;
  Pin(a.cpu);
  const pid_t child = fork();
  if (child < 0) {
    std::perror("bench_lcm_pingpong: fork");
    return 1;
  }
  if (child == 0) {
    if (a.echo_cpu != -2) Pin(a.echo_cpu);
    _exit(a.raw ? RawEcho(url) : Echo(a));
  }
  int rc = 0;
  if (a.raw) {
    RawPinger p(url);
    rc = Ping(p, a);
  } else {
    Pinger p(a.url);
    rc = Ping(p, a);
  }
  if (rc != 0) kill(child, SIGTERM);
  int st = 0;
  waitpid(child, &st, 0);
  if (rc == 0 && !(WIFEXITED(st) && WEXITSTATUS(st) == 0)) {
    std::fprintf(stderr, "bench_lcm_pingpong: the echo process failed\n");
    return 1;
  }
  return rc;
}
