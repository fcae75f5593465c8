#include "rt_app/security/auth_config.hpp"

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

namespace {
// "url" in quotes, built by appends (GCC 12 -O3 takes "\"" + string for an overlapping memcpy, -Wrestrict).
std::string Quoted(std::string_view url) {
  std::string q = "\"";
  q += url;
  q += '"';
  return q;
}
}  // namespace

std::string CheckBusUrl(std::string_view url, bool allow_lan, io::LcmUrl* out) {
  std::string why;
  if (!io::ParseLcmUrl(url, out, &why)) return Quoted(url) + ": " + why;
  if (out->ttl > 0 && !allow_lan) {
    return Quoted(url) + " has ttl=" + std::to_string(out->ttl) +
           ": LCM traffic would leave this host. Crossing the LAN is an explicit choice: set [hil] allow_lan = true "
           "(and read docs/HIL.md \"Security\"), or use ttl=0";
  }
  return "";
}

BusUrls CheckHilBusUrls(config::TableReader& r, std::string_view control_key, std::string_view ops_key, bool allow_lan) {
  BusUrls b;
  for (const std::string_view key : {control_key, ops_key}) {
    io::LcmUrl& u = key == control_key ? b.control : b.ops;
    const std::string why = CheckBusUrl(r.String(key), allow_lan, &u);
    if (!why.empty()) r.Fail(key, why);
  }
  if (b.control.SameBus(b.ops)) {
    r.Fail(ops_key, "is the same bus as " + std::string(control_key) + " (" + b.control.text +
                        "): they must differ in group or port (keeps telemetry off the 20 kHz loop)");
  }
  return b;
}

std::string LanWarning(const char* who, const std::string& key, const io::LcmUrl& url) {
  if (!url.network() || url.ttl <= 0) return "";
  return std::string(who) + ": WARNING: " + key + " = \"" + url.text + "\" has ttl=" + std::to_string(url.ttl) +
         ": LCM traffic leaves this host and crosses the LAN ([hil] allow_lan = true); anyone on it can read the "
         "telemetry and publish measurements (docs/HIL.md \"Security\")";
}

std::string LanWarnings(const char* who, std::initializer_list<std::pair<std::string, std::string>> key_urls) {
  std::string out;
  for (const auto& [key, url] : key_urls) {
    io::LcmUrl u;
    if (!io::ParseLcmUrl(url, &u, nullptr)) continue;
    const std::string w = LanWarning(who, key, u);
    if (!w.empty()) out += w + "\n";
  }
  return out;
}

bool IsNetworkUrl(std::string_view url) {
  io::LcmUrl u;
  return io::ParseLcmUrl(url, &u, nullptr) && u.network();
}

}  // namespace svoc::security
