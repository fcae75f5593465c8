// svoc-fault error classes: each carries the process exit code it maps to.
//   InputError  -> 2: bad input, malformed scenario, bench limit violation (nothing was sent)
//   TargetError -> 1: target / communication error
#pragma once

#include <stdexcept>
#include <string>

namespace svoc::fault {

inline constexpr int kExitOk = 0;
inline constexpr int kExitTarget = 1;
inline constexpr int kExitInput = 2;

class FaultError : public std::runtime_error {
 public:
  FaultError(const std::string& what, int exit_code) : std::runtime_error(what), exit_code_(exit_code) {}
  int exit_code() const noexcept { return exit_code_; }

 private:
  int exit_code_;
};

class InputError : public FaultError {
 public:
  explicit InputError(const std::string& what) : FaultError(what, kExitInput) {}
};

class TargetError : public FaultError {
 public:
  explicit TargetError(const std::string& what) : FaultError(what, kExitTarget) {}
};

}  // namespace svoc::fault
