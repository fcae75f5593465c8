#include "security/auth_config.hpp"

#include <cstdlib>

namespace svoc::security {

SecurityConfig LoadSecurityConfig(config::TableReader& r) {
  SecurityConfig c;
  c.key_file = r.String("key_file");
  if (c.key_file.empty()) r.Fail("key_file", "must name the key file (e.g. \"~/.config/svoc-hil/ops.key\")");
  c.require_auth = r.Bool("require_auth");
  c.replay_window_s = r.Number("replay_window_s", 0.1, 3600.0, "s");
  r.Finish();
  return c;
}

std::string ExpandHome(const std::string& path) {
  if (path == "~" || path.rfind("~/", 0) == 0) {
    const char* home = std::getenv("HOME");
    if (home && *home) return std::string(home) + path.substr(1);
  }
  return path;
}

std::string ResolveKeyFile(const std::string& cli_key_file, const SecurityConfig& c) {
  if (!cli_key_file.empty()) return ExpandHome(cli_key_file);
  if (const char* e = std::getenv(kKeyFileEnv); e && *e) return ExpandHome(e);
  return ExpandHome(c.key_file);
}

AuthSetup LoadAuthSetup(const std::string& cli_key_file, const SecurityConfig& c) {
  AuthSetup s;
  s.require_auth = c.require_auth;
  s.replay_window_s = c.replay_window_s;
  s.key_file = ResolveKeyFile(cli_key_file, c);
  if (!c.require_auth) return s;
  try {
    s.key = std::make_shared<const Key>(LoadKeyFile(s.key_file));
  } catch (const AuthError& e) {
    throw AuthError(std::string(e.what()) +
                    ". [security] require_auth = true: commands (setpoints, grid events, reset) must be signed with "
                    "this key (key file: --key-file, $" + kKeyFileEnv + " or [security] key_file)");
  }
  return s;
}

int UdpmTtl(std::string_view url) {
  if (url.rfind("udpm://", 0) != 0) return -1;
  const auto q = url.find('?');
  if (q == std::string_view::npos) return 0;
  std::string_view rest = url.substr(q + 1);
  while (!rest.empty()) {
    const auto amp = rest.find('&');
    const std::string_view kv = rest.substr(0, amp);
    if (kv.rfind("ttl=", 0) == 0) {
      const std::string_view v = kv.substr(4);
      if (v.empty() || v.size() > 3) return -2;
      int n = 0;
      for (const char ch : v) {
        if (ch < '0' || ch > '9') return -2;
        n = n * 10 + (ch - '0');
      }
      return n;
    }
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return 0;
}

bool IsNetworkUrl(std::string_view url) { return !url.empty() && url.rfind("memq://", 0) != 0; }

std::string LanWarning(const char* who, const std::string& key, const std::string& url) {
  const int ttl = UdpmTtl(url);
  if (ttl <= 0) return "";
  return std::string(who) + ": WARNING: " + key + " = \"" + url + "\" has ttl=" + std::to_string(ttl) +
         ": LCM traffic leaves this host and crosses the LAN ([hil] allow_lan = true); anyone on it can read the "
         "telemetry and publish measurements (docs/HIL.md \"Security\")";
}

}  // namespace svoc::security
