// The [security] table of config/svoc.toml, the key file's path resolution and the LAN check of
// the LCM URLs (docs/HIL.md "Security"). Start-up only; NOT real-time safe.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "config/config_reader.hpp"
#include "security/auth.hpp"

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

// ttl of an LCM udpm URL ("udpm://239.255.76.67:7667?ttl=1" -> 1; no ttl parameter -> 0, LCM's
// default); -1 for any other provider (memq://, file://...); -2 if the ttl is not a number.
int UdpmTtl(std::string_view url);
// False for an LCM URL nobody else can publish on (empty, memq:// = inside this process): no key needed.
bool IsNetworkUrl(std::string_view url);
// "warning: ..." line for a URL that leaves the host, "" otherwise.
std::string LanWarning(const char* who, const std::string& key, const std::string& url);

}  // namespace svoc::security
