// The [security] table of config/svoc.toml, the key file's path resolution and the LAN check of
// the LCM URLs (docs/HIL.md "Security"). Start-up only; NOT real-time safe.
#pragma once

#include <initializer_list>
#include <memory>
#include <utility>
#include <string>
#include <string_view>

#include "io_drivers/lcm/lcm_url.hpp"
#include "rt_app/config/config_reader.hpp"
#include "rt_app/security/auth.hpp"

namespace svoc::security {

struct SecurityConfig {
  std::string key_file = "~/.config/svoc-hil/ops.key";  // as written in the table ("~/" = $HOME)
  bool require_auth = true;
  double replay_window_s = 5.0;
};

SecurityConfig LoadSecurityConfig(config::TableReader& r);  // calls Finish()

// The environment variable that overrides [security] key_file (a command-line --key-file wins).
inline constexpr const char* kKeyFileEnv = "SVOC_KEY_FILE";

std::string ExpandHome(const std::string& path);
// --key-file (if non-empty) > $SVOC_KEY_FILE > [security] key_file; "~/" expanded.
std::string ResolveKeyFile(const std::string& cli_key_file, const SecurityConfig& c);

// What a receiving process (svoc-rt, svoc-plant) uses: the key and the replay window, or no key and
// require_auth = false (every command accepted unchecked).
struct AuthSetup {
  std::shared_ptr<const Key> key;
  bool require_auth = true;
  double replay_window_s = 5.0;
  std::string key_file;
};
// require_auth: loads the key, throws AuthError (file, reason, how to create one) if that fails.
// Not required: no key, whatever the file holds.
AuthSetup LoadAuthSetup(const std::string& cli_key_file, const SecurityConfig& c);

// The LCM bus URLs every process checks at start-up, with the one parser (io_drivers/lcm/lcm_url.hpp):
// a valid URL, ttl > 0 (traffic leaves the host) only with [hil] allow_lan. Returns "" if usable (and
// the parsed URL in *out), else the reason (without the key's name), e.g. for TableReader::Fail.
std::string CheckBusUrl(std::string_view url, bool allow_lan, io::LcmUrl* out);
// The [hil] table's two buses: each CheckBusUrl'ed, and on different buses (group and port: two URLs
// that differ only in an option reach the same sockets). Fails through `r`, naming the key; returns
// both parsed (their canonical `text` is what LCM must be given).
struct BusUrls {
  io::LcmUrl control, ops;
};
BusUrls CheckHilBusUrls(config::TableReader& r, std::string_view control_key, std::string_view ops_key, bool allow_lan);
// "warning: ..." line for a URL that leaves the host (ttl > 0), "" otherwise.
std::string LanWarning(const char* who, const std::string& key, const io::LcmUrl& url);
// The warning lines (each ending in a newline) of several (key, URL) pairs; unparsable / empty URLs
// are skipped (they were refused where they were read).
std::string LanWarnings(const char* who, std::initializer_list<std::pair<std::string, std::string>> key_urls);
// A bus others on the network can publish on (udpm): commands on it must be signed. False for
// memq:// (in-process) and an empty URL (no bus).
bool IsNetworkUrl(std::string_view url);

}  // namespace svoc::security
