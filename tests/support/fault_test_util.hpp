// Helpers for the svoc-fault tests: run the CLI in-process, temporary files, and a fake SCPI
// instrument (TCP server on 127.0.0.1, port 0) that records every byte it receives.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rt_app/fault/cli.hpp"

namespace svoc::fault::test {

struct CliResult {
  int rc = -1;
  std::string out, err;
};

inline CliResult Cli(const std::vector<std::string>& args) {
  std::ostringstream out, err;
  CliResult r;
  r.rc = RunCli(args, out, err, SVOC_SOURCE_DIR);
  r.out = out.str();
  r.err = err.str();
  return r;
}

inline std::string TempFile(const std::string& name, const std::string& content) {
  const auto dir = std::filesystem::temp_directory_path() / ("svoc_fault_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::ofstream(p) << content;
  return p.string();
}

// The shipped parameter table (config/svoc.toml) with the first line of each `key = ...` replaced by
// `key = value` (a key that is not there is added to [hil]).
inline std::string ShippedTableWith(const std::vector<std::pair<std::string, std::string>>& keys) {
  std::ifstream f(std::string(SVOC_SOURCE_DIR) + "/config/svoc.toml");
  std::stringstream ss;
  ss << f.rdbuf();
  std::string text = ss.str();
  for (const auto& [key, value] : keys) {
    const std::string head = "\n" + key + " = ";
    std::size_t at = text.find(head);
    if (at == std::string::npos) {
      at = text.find("\n[hil]\n");
      text.insert(at + 7, key + " = " + value + "\n");
      continue;
    }
    const std::size_t end = text.find_first_of("#\n", at + head.size());
    text.replace(at + head.size(), end - at - head.size(), value + " ");
  }
  return text;
}

// A bench file like config/bench.toml with some limits replaced.
inline std::string BenchFile(const std::string& name, double min_res = 0.0, double max_dur = 5.0, bool open = false,
                             const std::string& phases = R"(["a", "b", "c", "ab", "bc", "ca", "abc"])",
                             int per_minute = 12, const std::string& profile = "chroma_61800") {
  static int counter = 0;  // every bench file gets its own, empty event history
  const std::string history = TempFile(name + ".history." + std::to_string(++counter), "");
  std::ostringstream os;
  os << "[target]\nkind = \"scpi-tcp\"\nhost = \"127.0.0.1\"\nport = 5025\nprofile = \"" << profile
     << "\"\nnominal_v_rms = 50.0\nnominal_hz = 50.0\ntimeout_s = 1.0\n"
     << "[limits]\nmin_residual_pu = " << min_res << "\nmax_residual_pu = 1.1\nmax_duration_s = " << max_dur
     << "\nallow_open_ended = " << (open ? "true" : "false") << "\nallowed_phases = " << phases
     << "\nmax_events_per_minute = " << per_minute << "\nmax_frequency_step_hz = 1.0\nhistory_file = \"" << history
     << "\"\n";
  return TempFile(name, os.str());
}

// Fake instrument: answers *IDN? with `idn`, *OPC? with 1, other queries with 0. With drop_after > 0
// the FIRST connection is closed after that many lines (counting *IDN?); later ones behave.
class ScpiServer {
 public:
  explicit ScpiServer(std::string idn, int drop_after = 0) : idn_(std::move(idn)), drop_after_(drop_after) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    int one = 1;
    ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a);
    ::listen(fd_, 4);
    socklen_t len = sizeof a;
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
    thread_ = std::thread([this] { Loop(); });
  }
  ~ScpiServer() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  ScpiServer(const ScpiServer&) = delete;
  ScpiServer& operator=(const ScpiServer&) = delete;

  // Answer *IDN? with exactly these bytes (no line end added): a garbled / endless instrument.
  void SetRawIdn(std::string raw) {
    std::lock_guard<std::mutex> l(mu_);
    raw_idn_ = std::move(raw);
    have_raw_ = true;
  }
  int port() const { return port_; }
  std::string sport() const { return std::to_string(port_); }
  // Bytes received, one string per accepted connection.
  std::vector<std::string> connections() {
    std::lock_guard<std::mutex> l(mu_);
    return conns_;
  }
  std::string all() {
    std::string s;
    for (const auto& c : connections()) s += c;
    return s;
  }
  int accepted() {
    std::lock_guard<std::mutex> l(mu_);
    return static_cast<int>(conns_.size());
  }

 private:
  void Loop() {
    while (!stop_) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const int c = ::accept(fd_, nullptr, nullptr);
      if (c < 0) continue;
      std::size_t idx;
      {
        std::lock_guard<std::mutex> l(mu_);
        conns_.emplace_back();
        idx = conns_.size() - 1;
      }
      Serve(c, idx);
      ::close(c);
    }
  }
  void Serve(int c, std::size_t idx) {
    std::string buf;
    int lines = 0;
    while (!stop_) {
      pollfd p{c, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      char tmp[1024];
      const ssize_t n = ::read(c, tmp, sizeof tmp);
      if (n <= 0) return;
      {
        std::lock_guard<std::mutex> l(mu_);
        conns_[idx].append(tmp, static_cast<std::size_t>(n));
      }
      buf.append(tmp, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = buf.find('\n')) != std::string::npos) {
        std::string line = buf.substr(0, nl);
        buf.erase(0, nl + 1);
        ++lines;
        if (drop_after_ > 0 && idx == 0 && lines >= drop_after_) return;  // drop the link
        std::string reply;
        if (line == "*IDN?") {
          std::lock_guard<std::mutex> l(mu_);
          reply = have_raw_ ? raw_idn_ : idn_ + "\n";
        } else if (line == "*OPC?") {
          reply = "1\n";
        } else if (line.substr(0, line.find(' ')).ends_with("?")) {
          reply = "0\n";
        }
        if (!reply.empty()) (void)!::send(c, reply.data(), reply.size(), MSG_NOSIGNAL);
      }
    }
  }

  std::string idn_;
  std::string raw_idn_;
  bool have_raw_ = false;
  int drop_after_;
  int fd_ = -1;
  int port_ = 0;
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::mutex mu_;
  std::vector<std::string> conns_;
};

inline const char* kChromaIdn = "Chroma ATE,61845,618450001234,1.00,1.01,1.02";
inline const char* kPacificIdn = "Pacific Power Source,UPC-32,12345,5.22";
inline const char* kAmetekIdn = "California Instruments,MX45-3Pi,56789,4.10";

}  // namespace svoc::fault::test
