#include "rt_app/app/process_pool.hpp"

#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <exception>
#include <vector>

namespace svoc::app {
namespace {

using Clock = std::chrono::steady_clock;

struct Running {
  std::size_t job = 0;
  pid_t pid = -1;
  int fd = -1;
  Clock::time_point start;
  std::string out;
  bool killed = false;
};

void WriteAll(int fd, const std::string& s) {
  std::size_t off = 0;
  while (off < s.size()) {
    const ssize_t w = ::write(fd, s.data() + off, s.size() - off);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) _exit(4);  // the parent is gone or the pipe broke: nothing to report to
    off += static_cast<std::size_t>(w);
  }
}

[[noreturn]] void Child(int fd, std::size_t i, const std::function<std::string(std::size_t)>& work) {
  int status = 0;
  try {
    WriteAll(fd, work(i));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "job %zu: %s\n", i, e.what());
    status = 3;
  } catch (...) {
    status = 3;
  }
  ::close(fd);
  _exit(status);  // no atexit handlers, no flushing of the parent's buffers
}

bool Start(std::size_t i, const std::function<std::string(std::size_t)>& work, Running* r) {
  int p[2];
  if (::pipe(p) != 0) return false;
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(p[0]);
    ::close(p[1]);
    return false;
  }
  if (pid == 0) {
    ::close(p[0]);
    Child(p[1], i, work);
  }
  ::close(p[1]);
  *r = Running{i, pid, p[0], Clock::now(), {}, false};
  return true;
}

PoolResult Reap(Running& r, double timeout_s) {
  ::close(r.fd);
  int st = 0;
  while (::waitpid(r.pid, &st, 0) < 0 && errno == EINTR) {
  }
  PoolResult res;
  res.wall_s = std::chrono::duration<double>(Clock::now() - r.start).count();
  res.output = std::move(r.out);
  res.completed = WIFEXITED(st) && WEXITSTATUS(st) == 0;
  if (WIFSIGNALED(st)) {
    res.error = "killed by signal " + std::to_string(WTERMSIG(st));
    if (r.killed) res.error += " (timed out after " + std::to_string(static_cast<int>(timeout_s)) + " s)";
  } else if (!res.completed) {
    res.error = "exit status " + std::to_string(WEXITSTATUS(st));
  }
  return res;
}

}  // namespace

void RunInChildren(std::size_t n, const PoolOptions& opt, const std::function<std::string(std::size_t)>& work,
                   const std::function<void(std::size_t, PoolResult&&)>& on_done) {
  std::vector<Running> run;
  std::size_t next = 0;
  const std::size_t jobs = static_cast<std::size_t>(opt.jobs > 0 ? opt.jobs : 1);
  while (next < n || !run.empty()) {
    while (next < n && run.size() < jobs) {
      Running r;
      if (!Start(next, work, &r)) {
        PoolResult fail;
        fail.error = std::string("cannot start a worker process: ") + std::strerror(errno);
        on_done(next++, std::move(fail));
        continue;
      }
      run.push_back(std::move(r));
      ++next;
    }
    std::vector<pollfd> fds;
    for (const Running& r : run) fds.push_back({r.fd, POLLIN, 0});
    if (fds.empty()) continue;
    const int rc = ::poll(fds.data(), fds.size(), 200);
    if (rc < 0 && errno != EINTR) break;
    for (std::size_t k = run.size(); k-- > 0;) {
      Running& r = run[k];
      bool done = false;
      if (fds[k].revents & (POLLIN | POLLHUP | POLLERR)) {
        char buf[65536];
        const ssize_t got = ::read(r.fd, buf, sizeof buf);
        if (got > 0) r.out.append(buf, static_cast<std::size_t>(got));
        done = got == 0 || (got < 0 && errno != EINTR && errno != EAGAIN);
      }
      if (!done && !r.killed && std::chrono::duration<double>(Clock::now() - r.start).count() > opt.timeout_s) {
        ::kill(r.pid, SIGKILL);
        r.killed = true;
      }
      if (done) {
        const std::size_t job = r.job;
        PoolResult res = Reap(r, opt.timeout_s);
        run.erase(run.begin() + static_cast<long>(k));
        on_done(job, std::move(res));
      }
    }
  }
}

int AvailableCpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) {
    const int n = CPU_COUNT(&set);
    if (n > 0) return n;
  }
  const long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? static_cast<int>(n) : 1;
}

}  // namespace svoc::app
