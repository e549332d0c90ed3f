// The rigs the udev rule named (/dev/goniocal-rig-SERIAL), and `--port auto`.
#include <algorithm>
#include <map>

#include "io/error.h"
#include "transport/transport.h"

namespace goniocal::transport {

namespace fs = std::filesystem;

std::vector<RigPort> rig_ports(const fs::path& dev_dir) {
  constexpr std::string_view kPrefix = "goniocal-rig";
  std::map<std::string, std::vector<std::string>> links_by_device;
  std::error_code error;
  for (const fs::directory_entry& entry : fs::directory_iterator(dev_dir, error)) {
    const std::string name = entry.path().filename().string();
    if (name.compare(0, kPrefix.size(), kPrefix) != 0) continue;
    if (name.size() > kPrefix.size() && name[kPrefix.size()] != '-') continue;  // goniocal-rigX: not ours
    std::error_code gone;
    const fs::path device = fs::canonical(entry.path(), gone);
    if (gone) continue;
    links_by_device[device.string()].push_back(entry.path().string());
  }
  std::vector<RigPort> rigs;
  for (auto& [device, links] : links_by_device) {
    std::sort(links.begin(), links.end());
    // /dev/goniocal-rig points at one of the rigs: name each by its own -SERIAL link.
    const auto serial = std::find_if(links.begin(), links.end(), [&](const std::string& l) {
      return fs::path(l).filename().string().size() > kPrefix.size();
    });
    rigs.push_back({serial != links.end() ? *serial : links.front(), device});
  }
  std::sort(rigs.begin(), rigs.end(), [](const RigPort& a, const RigPort& b) { return a.link < b.link; });
  return rigs;
}

std::string resolve_port(const std::string& port, const fs::path& dev_dir) {
  if (port != "auto") return port;
  const std::vector<RigPort> rigs = rig_ports(dev_dir);
  if (rigs.size() == 1) return rigs.front().link;
  if (rigs.empty()) {
    std::string ports;
    try {
      for (const PortInfo& p : list_serial_ports()) ports += (ports.empty() ? "" : ", ") + p.name;
    } catch (const Error&) {
      // the message below still says what is missing
    }
    throw Error(ErrorKind::device, "--port auto: no rig found: no " + (dev_dir / "goniocal-rig-*").string() +
                                       " link (is the rig plugged in, and the goniocal package's udev rule "
                                       "installed? docs/packaging.md); serial ports: " +
                                       (ports.empty() ? std::string("none") : ports) + ": give --port");
  }
  std::string found;
  for (const RigPort& r : rigs) found += (found.empty() ? "" : ", ") + r.link + " (" + r.device + ")";
  throw Error(ErrorKind::usage,
              "--port auto: " + std::to_string(rigs.size()) + " rigs found: " + found + ": give --port with one of them");
}

}  // namespace goniocal::transport
