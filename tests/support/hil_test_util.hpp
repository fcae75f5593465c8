// Helpers for the two-process HIL tests: spawn processes, read LCM logs.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <lcm/eventlog.h>

namespace svoc::test {

struct Child {
  pid_t pid = -1;
  std::string log;  // stdout + stderr file
};

inline Child Spawn(const std::vector<std::string>& argv, const std::string& log) {
  Child c;
  c.log = log;
  c.pid = fork();
  if (c.pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    std::vector<char*> a;
    for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
    a.push_back(nullptr);
    execv(a[0], a.data());
    _exit(127);
  }
  return c;
}

inline int Wait(const Child& c) {
  int st = 0;
  if (waitpid(c.pid, &st, 0) < 0) return -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

// A fresh folder for one test's files: <tmp>/svoc_hil_<name>_<pid>.
inline std::string TmpDir(const std::string& name) {
  const std::string d = std::filesystem::temp_directory_path().string() + "/svoc_hil_" + name + "_" +
                        std::to_string(getpid());
  std::filesystem::create_directories(d);
  return d;
}

inline std::string Slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

// Every event of `channel` in an LCM log, as raw bytes.
inline std::vector<std::vector<std::uint8_t>> ReadLog(const std::string& path, const std::string& channel) {
  std::vector<std::vector<std::uint8_t>> out;
  lcm_eventlog_t* log = lcm_eventlog_create(path.c_str(), "r");
  if (!log) return out;
  while (lcm_eventlog_event_t* e = lcm_eventlog_read_next_event(log)) {
    if (channel == std::string(e->channel, static_cast<std::size_t>(e->channellen))) {
      const auto* d = static_cast<const std::uint8_t*>(e->data);
      out.emplace_back(d, d + e->datalen);
    }
    lcm_eventlog_free_event(e);
  }
  lcm_eventlog_destroy(log);
  return out;
}

}  // namespace svoc::test
