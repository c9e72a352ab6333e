// skeinctl's lab bring-up tools (issue 13), usable with skeind stopped:
// - `lab scan`: the discovery sweep (tello/sweep.hpp) over its own UDP socket (ephemeral port,
//   bound to --bind), and the table / JSON / paste-ready `drones:` YAML of what answered. The same
//   printers format skeind's `lab_scan` reply when skeind runs (it holds the command port).
// - `lab station`: puts one Tello EDU, reached on its own access point, into station mode with
//   `ap <ssid> <password>` (../shared/reference/tello-sdk.md, "Several drones at once").
// Blocking I/O; not control-loop code. Errors are ctl::Failure with skeinctl's exit codes.
#pragma once

#include <ostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "skein/tello/sweep.hpp"

namespace skein::daemon::ctl {

struct ScanOptions {
  std::vector<std::string> subnets;  // CIDR; each checked with tello::parse_cidr
  std::string bind_ip = "0.0.0.0";
  int drone_port = 8889;
  double rate_hz = 200;
  double timeout_s = 10;  // the whole sweep at most
};

/// Sweeps from an own UDP socket (ephemeral port). Throws Failure{kUsage} for a bad subnet or
/// option, Failure{kNoConnect} when the socket cannot be bound.
std::vector<tello::SweptDrone> scan_udp(const ScanOptions& o);

/// The drones as skeind's `lab_scan` reply and `--json` carry them: [{ip, serial, battery, sdk,
/// snr, reply_ms}], and back (entries that do not parse are skipped).
nlohmann::json scan_to_json(const std::vector<tello::SweptDrone>& drones);
std::vector<tello::SweptDrone> scan_from_json(const nlohmann::json& drones);
/// A table (address, serial, battery, SDK, Wi-Fi SNR, reply time), one drone a line.
std::string scan_table(const std::vector<tello::SweptDrone>& drones);
/// A `drones:` section to paste into the config: uav1.. in address order, ip + serial,
/// body_name = name, with a comment to check the body names.
std::string scan_yaml(const std::vector<tello::SweptDrone>& drones);

enum class ScanFormat { table, json, yaml };

/// `skeinctl lab scan`: subnets from --subnet, else the --config file's tello.discovery (its
/// tello.drone_port too); through skeind when its control socket answers (request
/// {"cmd":"lab_scan","subnets":[...]}), else from an own socket. Prints which path was used
/// (stderr for --json/--yaml, so their stdout stays pasteable) and the result. Exit code.
int lab_scan(ScanOptions o, const std::string& socket, const std::string& config_file,
             ScanFormat format, std::ostream& out, std::ostream& err);

struct StationOptions {
  std::string ssid, password;
  std::string drone_ip = "192.168.10.1";  // the drone's own access-point address
  int drone_port = 8889;
  std::string bind_ip = "0.0.0.0";
  double timeout_s = 3;  // per reply
};

/// Why `ssid`/`password` cannot go into `ap` ("" when fine): empty ssid, spaces (the SDK splits
/// the command on spaces), control characters, too long (ssid 32, password 63 bytes).
std::string station_credentials_error(const std::string& ssid, const std::string& password);

/// `command` (ok), `sn?` (printed), `ap <ssid> <password>`; prints the outcome and what to do next
/// on `out`. Exit: 0 the drone took it (it reboots), kRefused an error reply or a plain Tello's
/// silence to `ap`, kNoConnect no reply to `command`, kUsage bad options.
int station(const StationOptions& o, std::ostream& out, std::ostream& err);

}  // namespace skein::daemon::ctl
