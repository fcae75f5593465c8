// Result files written whole or not at all: every write, flush, sync, close and rename is checked,
// and a failure names the file and the system's reason (errno). Used by every program that writes a
// run's results (svoc-sim, svoc-log-report, ...).
//
//   AtomicFile   one file: written under a temporary name in the same folder, renamed over `path`
//                by Commit(); never committed (an error, an exception) = the temporary is removed.
//   OutputSet    one run's files in one folder, as a set: written into a private staging folder
//                inside it, moved in by Commit(): first the completion marker of the previous set
//                (the file named last, metrics.json) and the stale files this tool owns are removed,
//                then the new files are renamed in, the marker last. A folder holding the marker
//                holds one complete set; files the tool does not own (a log, notes) are never touched.
//                Never committed = the staging folder is removed, the folder is as it was.
//                The staging folder holds a lock (flock(2) on `.staging-*/.lock`) for the set's
//                life; an OutputSet made on a folder first removes the staging folders whose lock
//                nobody holds (a run killed by SIGKILL or a power cut), never one of a live run.
//
// Exit codes the callers map these to: FolderError (the folder cannot be created or written: nothing
// ran) -> 2; WriteError (a write failed during or after the run: disk full, I/O error) -> 1.
// NOT real-time safe (file I/O, allocates).
#pragma once

#include <cstdio>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace svoc::out {

class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
class FolderError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// `s` with every byte that is not printable UTF-8 (invalid sequences, control characters)
// written as \xNN: safe in a terminal line and in JSON, and still tells which bytes the name held.
std::string Printable(std::string_view s);

class AtomicFile {
 public:
  explicit AtomicFile(std::string path);  // throws WriteError (cannot create the temporary)
  // A file others may watch grow (a record read while the run goes on): the temporary is the
  // visible `path` + `partial_suffix` (e.g. "board.csv.partial"; one left by a killed run is
  // replaced), still renamed to `path` only by Commit().
  AtomicFile(std::string path, std::string_view partial_suffix);
  ~AtomicFile();                          // not committed: the temporary is removed
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  // Each throws WriteError naming the file and errno as soon as the C library reports a failure.
  void Write(std::string_view s);
  void Printf(const char* fmt, ...) __attribute__((format(printf, 2, 3)));
  // fflush + fsync + fclose + rename over path(), each checked; throws WriteError.
  void Commit();
  const std::string& path() const { return path_; }

 private:
  [[noreturn]] void Fail(const char* what, int err);
  std::string path_, tmp_;
  std::FILE* f_ = nullptr;
  bool committed_ = false;
};

// Runs a program's main so that nothing it throws aborts it (std::terminate, exit 134): an escaped
// exception is printed as "<program>: <what>" (escaped) and the exit code is 1.
int RunGuarded(const char* program, int (*main)(int, char**), int argc, char** argv);

// `text` to `path` through an AtomicFile.
void WriteWholeFile(const std::string& path, std::string_view text);

class OutputSet {
 public:
  // Creates `dir` (and its parents) and a staging folder in it. `owned`: every file name this tool
  // writes into such a folder (stale ones of an earlier run are removed at Commit); `marker`: the one
  // named last, whose presence means "a complete set" (one of `owned`). Throws FolderError.
  OutputSet(std::string dir, std::initializer_list<std::string_view> owned, std::string_view marker);
  ~OutputSet();  // not committed: the staging folder is removed, `dir` is untouched
  OutputSet(const OutputSet&) = delete;
  OutputSet& operator=(const OutputSet&) = delete;

  // Where to write `name` (one of `owned`) now: a path inside the staging folder.
  std::string Path(std::string_view name) const;
  // Moves every file written to Path() into dir(), the marker last; throws WriteError.
  void Commit();
  // `message` (a WriteError's) with the staging paths written as the files' real names in dir().
  std::string Unstaged(std::string message) const;
  const std::string& dir() const { return dir_; }
  const std::string& staging() const { return staging_; }
  // The staging folders of dead runs removed when this set was made (their paths).
  const std::vector<std::string>& removed_stale() const { return removed_stale_; }

 private:
  std::string dir_, staging_, marker_;
  std::vector<std::string> owned_;
  std::vector<std::string> removed_stale_;
  int lock_fd_ = -1;  // flock(LOCK_EX) on staging_/.lock: this set is alive
  bool committed_ = false;
};

}  // namespace svoc::out
