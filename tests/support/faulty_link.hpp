// A seeded, deterministic fault-injecting man in the middle for the board link, for tests:
//
//   serial:  svoc-rt --serial-dev LINK  <->  pty A  <->  SerialFaultProxy  <->  pty B  <->  svoc-board-emu --serial-fd
//   CAN:     svoc-rt --can-if vcan0     <->  vcan0 <->  CanFaultGateway   <->  vcan1 <->  svoc-board-emu --can vcan1
//
// Per direction it drops, corrupts, duplicates, delays (by N later frames of that direction or by T us)
// or "stales" (re-sends the previous measurement's sample number with a fresh rolling counter: a board
// whose sample counter is stuck) a chosen fraction of the frames of chosen kinds, and counts exactly
// what it did. Frame-aware on serial through the COBS 0x00 delimiter; optionally also raw bit flips in
// the byte stream. Deterministic: the action for the index-th frame of a kind in a direction is a hash
// of (seed, direction, kind, index) (Decide()), so the affected frames do not depend on how wall-clock
// heartbeats interleave, and a test can predict them.
//
// CAN "corruption": vcan has no CRC and a payload bit flip would NOT be detectable by the protocol
// (only by the rolling counter / range checks). A real bus discards a frame with a CRC / bit / form
// error and every node sees an error frame; with automatic retransmission the frame then arrives
// later (that is the `delay` fault), in one-shot mode or past its deadline it is lost. So `corrupt` on
// CAN = drop the frame + an error frame (protocol violation, CRC sequence) on both interfaces.
#pragma once

#include <atomic>
#include <cstdint>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace svoc::test {

enum class LinkDir : int { kCtrlToBoard = 0, kBoardToCtrl = 1 };
enum class FaultAction : std::uint8_t { kForward, kDrop, kCorrupt, kDuplicate, kDelay, kStale };
const char* ActionName(FaultAction a);

// Frame kinds (the serial message type nibble; CAN ids are mapped to the same numbers).
namespace fkind {
inline constexpr std::uint8_t kMeas = 0x1, kCmdVref = 0x3, kCmdMod = 0x4, kCtrlHb = 0x5, kBoardHb = 0x6, kFault = 0x7;
inline constexpr std::uint8_t kOther = 0xF;
inline constexpr std::uint32_t Bit(std::uint8_t k) { return 1u << k; }
inline constexpr std::uint32_t kCmds = Bit(kCmdVref) | Bit(kCmdMod);
}  // namespace fkind

struct DirFaults {
  // Fractions of the eligible frames (at most one action per frame, tried in this order).
  double drop = 0, corrupt = 0, duplicate = 0, delay = 0, stale = 0;
  int delay_frames = 1;          // a delayed frame goes out after this many later eligible frames of this direction
  std::int64_t delay_us = 0;     // > 0: after this long instead
  std::uint32_t kinds = 0xFFFF;  // eligible kinds (fkind::Bit)
  // Scripted burst: `burst_action` on eligible frames with per-kind index in [burst_first, +burst_len).
  std::int64_t burst_first = -1;
  int burst_len = 0;
  FaultAction burst_action = FaultAction::kDrop;
  double byte_flip = 0;          // serial: probability per byte of one bit flip (not frame aware)
};

struct FaultEvent {
  LinkDir dir;
  std::uint8_t kind;
  std::uint64_t index;    // per (direction, kind)
  FaultAction action;
  std::int64_t sample;    // sample carried by the frame (meas / cmd), -1 if none
};

struct DirCounts {
  std::uint64_t frames = 0, forwarded = 0, dropped = 0, corrupted = 0, duplicated = 0, delayed = 0, staled = 0;
  std::uint64_t bytes = 0, byte_flips = 0, byte_flip_frames = 0;  // raw mode: frames with >= 1 flipped byte
  std::uint64_t unplugged = 0;  // frames discarded while the cable was pulled
  std::uint64_t error_frames = 0;  // CAN: error frames injected
};

struct FaultConfig {
  std::uint64_t seed = 1;
  DirFaults dir[2];  // indexed by LinkDir
};

// The deterministic decision (exposed so tests can predict the affected frames).
FaultAction Decide(const FaultConfig& cfg, LinkDir dir, std::uint8_t kind, std::uint64_t index);
double Uniform01(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c);

class FaultProxyBase {
 public:
  virtual ~FaultProxyBase();
  void Stop();
  DirCounts counts(LinkDir d) const;
  std::vector<FaultEvent> events() const;  // every non-forward action, in order
  // Index of the last frame of `kind` delivered intact (forwarded, duplicated, staled); -1 if none.
  // A receiver sees a rolling-counter gap only for a lost frame followed by an intact one.
  std::int64_t last_ok_index(LinkDir d, std::uint8_t kind) const;

 protected:
  void Record(const FaultEvent& e);
  mutable std::mutex mu_;
  FaultConfig cfg_;
  DirCounts counts_[2];
  std::vector<FaultEvent> events_;
  std::uint64_t kind_index_[2][16] = {};
  std::int64_t last_ok_[2][16] = {{-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1},
                                  {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1}};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

class SerialFaultProxy final : public FaultProxyBase {
 public:
  // dir: where the symlink `ctrl_link` (svoc-rt's --serial-dev) is created.
  SerialFaultProxy(FaultConfig cfg, std::string ctrl_link);
  ~SerialFaultProxy() override;
  bool Start(std::string* error);
  const std::string& ctrl_link() const { return link_; }
  int board_fd() const { return board_master_; }  // pass to svoc-board-emu --serial-fd (clear FD_CLOEXEC)
  void CloseBoardFdCopy();                        // after the emulator inherited it
  // Cable pulled: the controller-side pty master is closed (svoc-rt sees a hang-up); frames from the
  // board are discarded. Plug(): a new pty pair, the link re-pointed to it.
  void Unplug();
  bool Plug();
  std::uint64_t plugs() const { return plugs_.load(); }

 private:
  struct Pending {
    std::vector<std::uint8_t> bytes;
    std::int64_t release_ns = 0;
    std::uint64_t release_after = 0;  // frames-forwarded count of the direction
  };
  bool OpenCtrlPair(std::string* error);
  void Run();
  void OnFrame(int d, std::vector<std::uint8_t>& frame);
  void Emit(int d, const std::uint8_t* p, std::size_t n);
  void ReleaseDue(int d, bool by_count);
  std::string link_;
  int ctrl_master_ = -1, ctrl_slave_keep_ = -1;  // pty A
  int board_master_ = -1, board_slave_ = -1;     // pty B
  std::vector<std::uint8_t> acc_[2];
  std::deque<Pending> delayed_[2];
  std::uint64_t forwarded_frames_[2] = {};
  std::int64_t last_meas_sample_ = -1;
  std::uint64_t byte_index_[2] = {};
  std::atomic<int> request_{0};  // 1 unplug, 2 plug
  std::atomic<int> done_{0};
  std::atomic<bool> unplugged_{false};
  std::atomic<std::uint64_t> plugs_{0};
  bool plug_ok_ = false;
};

class CanFaultGateway final : public FaultProxyBase {
 public:
  CanFaultGateway(FaultConfig cfg, std::string ctrl_if = "vcan0", std::string board_if = "vcan1");
  ~CanFaultGateway() override;
  bool Start(std::string* error);
  // Injects one error frame (can_id = CAN_ERR_FLAG | id_bits, data as given) on an interface.
  bool InjectError(const std::string& ifname, std::uint32_t id_bits, const std::uint8_t data[8]);

 private:
  void Run();
  std::string ifs_[2];  // [0] controller side, [1] board side
  int sock_[2] = {-1, -1};
  struct Pending {
    std::uint8_t frame[72];
    std::size_t len;
    std::int64_t release_ns = 0;
    std::uint64_t release_after = 0;
  };
  std::deque<Pending> delayed_[2];
  std::uint64_t forwarded_frames_[2] = {};
  std::int64_t last_meas_sample_ = -1;
};

}  // namespace svoc::test
