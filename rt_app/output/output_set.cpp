#include "rt_app/output/output_set.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdarg>
#include <cstring>
#include <filesystem>

namespace svoc::out {
namespace {

namespace fs = std::filesystem;

std::string Reason(int err) { return std::strerror(err); }

// Length of the valid UTF-8 sequence at s[i] (a printable one), 0 if invalid.
std::size_t Utf8Length(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  std::size_t n = 0;
  std::uint32_t cp = 0;
  if (b < 0x80) return (b >= 0x20 && b != 0x7f) ? 1 : 0;
  if ((b & 0xe0) == 0xc0) n = 2, cp = b & 0x1f;
  else if ((b & 0xf0) == 0xe0) n = 3, cp = b & 0x0f;
  else if ((b & 0xf8) == 0xf0) n = 4, cp = b & 0x07;
  else return 0;
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    const auto c = static_cast<unsigned char>(s[i + k]);
    if ((c & 0xc0) != 0x80) return 0;
    cp = (cp << 6) | (c & 0x3f);
  }
  const std::uint32_t min_cp[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < min_cp[n] || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) return 0;  // overlong, surrogate
  if (cp >= 0x80 && cp < 0xa0) return 0;                                              // C1 controls
  return n;
}

std::string Parent(const std::string& path) {
  const fs::path p = fs::path(path).parent_path();
  return p.empty() ? "." : p.string();
}

void SyncFolder(const std::string& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL && err != EROFS) {
    throw WriteError(Printable(dir) + ": cannot sync the folder: " + Reason(err));
  }
}

void SyncFile(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw WriteError(Printable(path) + ": cannot open to sync: " + Reason(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL) throw WriteError(Printable(path) + ": cannot sync: " + Reason(err));
}

void RemoveIfThere(const std::string& path) {
  if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
    throw WriteError(Printable(path) + ": cannot remove the previous run's file: " + Reason(errno));
  }
}

constexpr std::string_view kStagingPrefix = ".staging-";
constexpr const char* kLockName = "/.lock";

// Removes the staging folders in `dir` left by runs that died (SIGKILL, power cut): a folder whose
// lock file exists and can be locked. A live run holds its lock; a folder without a lock file is
// one being made this instant (mkdtemp before the lock) or not ours: both are left alone.
std::vector<std::string> RemoveStaleStaging(const std::string& dir) {
  std::vector<std::string> removed;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!name.starts_with(kStagingPrefix) || !it->is_directory(ec) || it->is_symlink(ec)) continue;
    const std::string path = it->path().string();
    const int fd = ::open((path + kLockName).c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    if (fd < 0) continue;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
      std::error_code rec;
      fs::remove_all(path, rec);
      if (!rec) removed.push_back(path);
    }
    ::close(fd);
  }
  return removed;
}

}  // namespace

std::string Printable(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size();) {
    const std::size_t n = Utf8Length(s, i);
    if (n > 0) {
      out.append(s.substr(i, n));
      i += n;
    } else {
      char hex[5];
      std::snprintf(hex, sizeof hex, "\\x%02x", static_cast<unsigned char>(s[i]));
      out += hex;
      ++i;
    }
  }
  return out;
}

AtomicFile::AtomicFile(std::string path) : AtomicFile(std::move(path), std::string_view{}) {}

AtomicFile::AtomicFile(std::string path, std::string_view partial_suffix) : path_(std::move(path)) {
  int fd = -1;
  if (partial_suffix.empty()) {
    tmp_ = Parent(path_) + "/." + fs::path(path_).filename().string() + ".tmp-XXXXXX";
    fd = ::mkostemp(tmp_.data(), O_CLOEXEC);
  } else {
    tmp_ = path_ + std::string(partial_suffix);
    fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0600);
  }
  if (fd < 0) {
    const int err = errno;
    tmp_.clear();
    throw WriteError(Printable(path_) + ": cannot create: " + Reason(err));
  }
  ::fchmod(fd, 0644);  // a result file, readable like one written by fopen (mkstemp makes 0600)
  f_ = ::fdopen(fd, "w");
  if (!f_) {
    const int err = errno;
    ::close(fd);
    Fail("cannot open", err);
  }
}

AtomicFile::~AtomicFile() {
  if (f_) std::fclose(f_);
  if (!committed_ && !tmp_.empty()) ::unlink(tmp_.c_str());
}

void AtomicFile::Fail(const char* what, int err) {
  if (f_) std::fclose(f_);
  f_ = nullptr;
  if (!tmp_.empty()) ::unlink(tmp_.c_str());
  tmp_.clear();
  throw WriteError(Printable(path_) + ": " + what + ": " + Reason(err));
}

void AtomicFile::Write(std::string_view s) {
  if (!f_) Fail("write after an error", EBADF);
  if (!s.empty() && std::fwrite(s.data(), 1, s.size(), f_) != s.size()) Fail("write failed", errno);
}

void AtomicFile::Printf(const char* fmt, ...) {
  if (!f_) Fail("write after an error", EBADF);
  va_list ap;
  va_start(ap, fmt);
  const int n = std::vfprintf(f_, fmt, ap);
  const int err = errno;
  va_end(ap);
  if (n < 0) Fail("write failed", err);
}

void AtomicFile::Commit() {
  if (!f_) Fail("commit after an error", EBADF);
  if (std::fflush(f_) != 0 || std::ferror(f_)) Fail("write failed", errno ? errno : EIO);
  if (::fsync(::fileno(f_)) != 0 && errno != EINVAL) Fail("sync failed", errno);
  std::FILE* f = f_;
  f_ = nullptr;
  if (std::fclose(f) != 0) Fail("close failed", errno);
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) Fail("cannot rename the finished file into place", errno);
  committed_ = true;
  SyncFolder(Parent(path_));
}

int RunGuarded(const char* program, int (*main)(int, char**), int argc, char** argv) {
  try {
    return main(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: %s\n", program, Printable(e.what()).c_str());
  } catch (...) {
    std::fprintf(stderr, "%s: an unknown exception\n", program);
  }
  return 1;
}

void WriteWholeFile(const std::string& path, std::string_view text) {
  AtomicFile f(path);
  f.Write(text);
  f.Commit();
}

OutputSet::OutputSet(std::string dir, std::initializer_list<std::string_view> owned, std::string_view marker)
    : dir_(std::move(dir)), marker_(marker) {
  for (auto o : owned) owned_.emplace_back(o);
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec) throw FolderError(Printable(dir_) + ": cannot create the output folder: " + ec.message());
  if (!fs::is_directory(dir_, ec)) {
    throw FolderError(Printable(dir_) + ": cannot create the output folder: " + std::error_code(ENOTDIR, std::generic_category()).message());
  }
  removed_stale_ = RemoveStaleStaging(dir_);
  std::string t = dir_ + "/" + std::string(kStagingPrefix) + "XXXXXX";
  if (!::mkdtemp(t.data())) throw FolderError(Printable(dir_) + ": cannot write in the output folder: " + Reason(errno));
  staging_ = t;
  // Locked, then checked still there: another program's clean-up may have taken the folder in the
  // instant between creating the lock file and locking it.
  const std::string lock = staging_ + kLockName;
  errno = 0;
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  struct stat mine {}, there {};
  if (lock_fd_ < 0 || ::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0 || ::fstat(lock_fd_, &mine) != 0 ||
      ::stat(lock.c_str(), &there) != 0 || mine.st_ino != there.st_ino || mine.st_dev != there.st_dev) {
    const int err = errno ? errno : EAGAIN;
    if (lock_fd_ >= 0) ::close(lock_fd_);
    lock_fd_ = -1;
    fs::remove_all(staging_, ec);
    throw FolderError(Printable(dir_) + ": cannot write in the output folder: " + Reason(err));
  }
}

OutputSet::~OutputSet() {
  if (!committed_ && !staging_.empty()) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
  if (lock_fd_ >= 0) ::close(lock_fd_);  // after the removal: no one else removes a folder we still use
}

std::string OutputSet::Path(std::string_view name) const {
  if (std::find(owned_.begin(), owned_.end(), name) == owned_.end()) {
    throw std::logic_error("OutputSet: \"" + std::string(name) + "\" is not one of the tool's output names");
  }
  return staging_ + "/" + std::string(name);
}

std::string OutputSet::Unstaged(std::string message) const {
  const std::string from = Printable(staging_), to = Printable(dir_);
  for (std::size_t at; !from.empty() && (at = message.find(from)) != std::string::npos;) message.replace(at, from.size(), to);
  return message;
}

void OutputSet::Commit() {
  std::vector<std::string> staged;
  for (const auto& name : owned_) {
    if (::access((staging_ + "/" + name).c_str(), F_OK) == 0) staged.push_back(name);
  }
  for (const auto& name : staged) SyncFile(staging_ + "/" + name);
  // 1. The folder stops holding a complete set: the previous marker goes first.
  RemoveIfThere(dir_ + "/" + marker_);
  // 2. Stale files of an earlier run (this tool's names that this run did not write).
  for (const auto& name : owned_) {
    if (std::find(staged.begin(), staged.end(), name) == staged.end()) RemoveIfThere(dir_ + "/" + name);
  }
  // 3. The new files, the marker last.
  std::stable_partition(staged.begin(), staged.end(), [&](const std::string& n) { return n != marker_; });
  for (const auto& name : staged) {
    const std::string from = staging_ + "/" + name, to = dir_ + "/" + name;
    if (std::rename(from.c_str(), to.c_str()) != 0) {
      throw WriteError(Printable(to) + ": cannot move the finished file into place: " + Reason(errno));
    }
  }
  committed_ = true;
  std::error_code ec;
  fs::remove_all(staging_, ec);  // empty, or files that are not outputs (a plot script's cache)
  SyncFolder(dir_);
}

}  // namespace svoc::out
