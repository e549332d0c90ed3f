// `goniocal flash [FIRMWARE] --port P`: update the rig controller through its ROM bootloader.
// Without FIRMWARE it flashes the installed image (the goniocal-firmware package's).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli/commands.h"
#include "cli/rig_options.h"
#include "cli/style.h"
#include "flash/entry_sequence.h"
#include "flash/flasher.h"
#include "io/error.h"
#include "io/progress.h"
#include "io/verbosity.h"
#include "rig/rig_client.h"
#include "transport/transport.h"

namespace goniocal::cli {
namespace {

using nlohmann::json;

struct FlashCommandOptions {
  std::string firmware;
  RigPortOptions rig;
  std::string entry = "protocol";
  std::string lines;
  std::string bootloader_parity;
  bool no_start = false;
  bool no_confirm = false;
  bool unprotect = false;
  bool yes = false;
  bool dry_run = false;
  bool json_output = false;
};

constexpr const char* kInstalledImage = "goniocal-fw-stm32f4.elf";

// Where an installed image is looked for: beside the installed program (a prefix moved as a
// whole still finds its own firmware), then under the prefix this program was built for.
std::vector<std::filesystem::path> installed_image_candidates() {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  std::error_code error;
  const fs::path program = fs::read_symlink("/proc/self/exe", error);
  if (!error) candidates.push_back((program.parent_path() / GONIOCAL_FIRMWARE_DIR_FROM_BINDIR / kInstalledImage).lexically_normal());
  const fs::path configured = fs::path(GONIOCAL_FIRMWARE_DIR) / kInstalledImage;
  if (candidates.empty() || candidates.front() != configured) candidates.push_back(configured);
  return candidates;
}

// FIRMWARE when given; else the installed image, which must be this host's version.
std::string image_to_flash(const FlashCommandOptions& o) {
  if (!o.firmware.empty()) return o.firmware;
  std::string looked;
  for (const auto& candidate : installed_image_candidates()) {
    if (std::filesystem::is_regular_file(candidate)) return candidate.string();
    looked += (looked.empty() ? "" : ", ") + candidate.string();
  }
  throw Error(ErrorKind::usage, "no firmware image given and none is installed (looked for " + looked +
                                    "): give the image's path, or install the goniocal-firmware package");
}

// Is a ROM bootloader answering on the port (the chip waits there after a failed flash)?
bool bootloader_answers(const FlashCommandOptions& o) {
  try {
    transport::SerialSettings serial;
    serial.baud = o.rig.baud;
    const bool pty = transport::is_pty(o.rig.port);
    serial.parity =
        transport::parse_parity(o.bootloader_parity.empty() ? (pty ? "none" : "even") : o.bootloader_parity);
    auto line = transport::open_transport(o.rig.port, serial);
    flash::Bootloader bootloader(*line);
    bootloader.synchronise(2);
    return true;
  } catch (const Error&) {
    return false;
  }
}

// --unprotect: a person agrees to lose the whole flash, typing "erase" (or said --yes).
bool confirm_mass_erase(const FlashCommandOptions& o) {
  if (o.yes) return true;
  std::fprintf(stderr,
               "goniocal: the chip is read-protected. Lifting the protection mass-erases its WHOLE flash (the "
               "firmware and anything else stored there); then the image is written.\n"
               "Type 'erase' to go on: ");
  std::fflush(stderr);
  char answer[64] = {};
  if (!std::fgets(answer, sizeof answer, stdin)) return false;
  return std::string(answer) == "erase\n" || std::string(answer) == "erase";
}

// Asks the running firmware to jump to the ROM bootloader; returns what it ran before.
json enter_through_protocol(const FlashCommandOptions& o) {
  auto rig = open_rig(o.rig);
  const rig::RigIdentity before = rig->info();
  rig->enter_bootloader();
  rig.reset();  // closes the port: the bootloader speaks AN3155 on it from now on
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return {{"firmware_version", before.firmware_version}, {"build_id", before.build_id}};
}

// After GO the new firmware boots; it must answer IDENTIFY with the version just written.
json confirm_running(const FlashCommandOptions& o, const flash::FirmwareRecord& record) {
  std::unique_ptr<rig::RigClient> rig;
  for (int attempt = 0;; ++attempt) {
    try {
      rig = open_rig(o.rig);
      break;
    } catch (const Error&) {
      if (attempt == 4) throw;
      std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
  }
  const std::string version = rig->info().firmware_version;
  const std::string build = rig->info().build_id;
  // IDENTIFY carries 16 characters of the build id; the record keeps up to 47.
  if (version != record.firmware_version || record.build_id.compare(0, build.size(), build) != 0) {
    throw Error(ErrorKind::incompatible, "flashing succeeded but the rig now reports firmware " + version + " (" +
                                             build + "), not the " + record.firmware_version + " (" +
                                             record.build_id + ") just written: did it boot the old image?");
  }
  return {{"firmware_version", version}, {"build_id", build}};
}

void run_flash(const FlashCommandOptions& o) {
  const std::string image_path = image_to_flash(o);
  const flash::FirmwareImage image = flash::load_firmware_image(image_path);
  flash::FlashOptions options;
  const flash::FirmwareRecord record = flash::check_image_fits_target(image, options.target);
  if (o.firmware.empty() && record.firmware_version != GONIOCAL_VERSION) {
    throw Error(ErrorKind::incompatible, "the installed image " + image_path + " is firmware " + record.firmware_version +
                                             ", this host is goniocal " + GONIOCAL_VERSION +
                                             ": install the matching goniocal-firmware, or give the image's path");
  }
  if (!o.json_output && !o.dry_run) {
    io::info("image: %s, firmware %s (%s), board %s, %zu bytes", image_path.c_str(), record.firmware_version.c_str(),
             record.build_id.c_str(), record.board_name.c_str(), image.bytes.size());
  }
  json out = {{"image", image_path},
              {"image_firmware_version", record.firmware_version},
              {"image_build_id", record.build_id},
              {"image_board", record.board_name},
              {"image_bytes", image.bytes.size()}};
  if (o.dry_run) {
    // What would happen, from the image alone: the port is not opened.
    json sectors = json::array();
    for (uint16_t s : options.target.sectors_covering(image.base, image.bytes.size())) sectors.push_back(s);
    out["sectors_to_erase"] = sectors;
    out["port"] = o.rig.port.empty() ? json(nullptr) : json(o.rig.port);
    out["dry_run"] = true;
    if (o.json_output) std::printf("%s\n", out.dump(2).c_str());
    else std::printf("would flash %s (firmware %s, build %s, board %s, %zu bytes at %s) into sectors %s%s\n",
                     image_path.c_str(), record.firmware_version.c_str(), record.build_id.c_str(),
                     record.board_name.c_str(), image.bytes.size(), flash::hex32(image.base).c_str(),
                     sectors.dump().c_str(), o.rig.port.empty() ? "" : (" of the rig on " + o.rig.port).c_str());
    return;
  }
  if (o.rig.port.empty()) throw Error(ErrorKind::usage, "--port is required (only --dry-run goes without)");

  if (o.entry == "protocol") {
    try {
      out["before"] = enter_through_protocol(o);
    } catch (const Error& e) {
      // No firmware answered: a chip left in its ROM bootloader (a failed flash, BOOT0 held high)
      // is flashed as it is, so the recovery hint works as written.
      if (e.kind() != ErrorKind::communication && e.kind() != ErrorKind::incompatible) throw;
      if (!bootloader_answers(o)) {
        throw Error(e.kind(), std::string(e.what()) +
                                  "; no ROM bootloader answers either (hold BOOT0 high and reset the board, then "
                                  "flash with --entry none)");
      }
      if (!o.json_output) io::info("no firmware answered, but the ROM bootloader did: flashing through it");
      out["before"] = "bootloader";
    }
  }
  const flash::EntrySequence lines = flash::parse_entry_sequence(o.lines);

  transport::SerialSettings serial;
  serial.baud = o.rig.baud;
  // AN3155 needs 8E1; a pseudo-terminal cannot carry parity, so an emulator is spoken to 8N1.
  const bool pty = transport::is_pty(o.rig.port);
  serial.parity = transport::parse_parity(o.bootloader_parity.empty() ? (pty ? "none" : "even") : o.bootloader_parity);
  flash::FlashReport report;
  {
    auto line = transport::open_transport(o.rig.port, serial);
    if (o.entry == "lines") flash::play_sequence(*line, lines.enter);  // BOOT0 high, pulse NRST
    flash::Bootloader bootloader(*line);
    std::unique_ptr<io::Progress> bar;
    std::string stage;
    options.start_after = !o.no_start;
    options.unprotect = o.unprotect;
    options.confirm = [&o] { return confirm_mass_erase(o); };
    options.progress = [&](const flash::FlashProgress& p) {
      if (o.json_output) return;
      if (stage != p.stage) {
        stage = std::string(p.stage);
        const std::string unit = stage == "erase" ? "sectors" : "bytes";
        if (bar) bar->restart(stage, p.total, unit);
        else bar = std::make_unique<io::Progress>(stage, p.total, unit);
      }
      bar->update(p.done);
    };
    report = flash::flash_image(bootloader, image, options);
    if (o.entry == "lines" && !o.no_start) flash::play_sequence(*line, lines.exit);  // BOOT0 low, reset
  }
  json sectors = json::array();
  for (uint16_t s : report.sectors_erased) sectors.push_back(s);
  out["sectors_erased"] = sectors;
  out["bytes_written"] = report.bytes_written;
  out["bytes_verified"] = report.bytes_verified;
  char pid[8];
  std::snprintf(pid, sizeof pid, "0x%03x", report.bootloader.product_id);
  out["product_id"] = pid;
  out["bootloader_version"] = std::to_string(report.bootloader.version >> 4) + "." +
                              std::to_string(report.bootloader.version & 0xF);
  out["started"] = !o.no_start;
  out["unprotected"] = report.unprotected;
  if (!o.no_start && !o.no_confirm) out["after"] = confirm_running(o, record);
  if (o.json_output) std::printf("%s\n", out.dump(2).c_str());
  else std::printf("flashed %zu bytes into sectors %s, verified%s\n", image.bytes.size(), sectors.dump().c_str(),
                   out.contains("after") ? ("; rig runs " + out["after"]["firmware_version"].get<std::string>()).c_str()
                                         : "");
}

}  // namespace

void add_flash_commands(CLI::App& app, int& exit_code) {
  auto o = std::make_shared<FlashCommandOptions>();
  auto* cmd = app.add_subcommand("flash", "Write a firmware image (.bin, .hex, .elf) into the rig controller");
  shown_default(cmd->add_option("firmware", o->firmware, "Firmware image")->check(CLI::ExistingFile),
                std::string("the installed ") + GONIOCAL_FIRMWARE_DIR + "/" + kInstalledImage);
  add_rig_port_options(*cmd, o->rig);
  cmd->get_option("--port")->required(false);  // --dry-run needs none; run_flash asks for it
  cmd->add_option("--entry", o->entry,
                  "How to reach the ROM bootloader: protocol (ask the running firmware), lines (DTR/RTS), "
                  "none (already there: BOOT0 high and reset); protocol also finds a chip already waiting in its "
                  "bootloader")
      ->capture_default_str()
      ->check(CLI::IsMember({"protocol", "lines", "none"}));
  cmd->add_option("--lines", o->lines, "DTR/RTS sequence for BOOT0/NRST as stm32flash -i, e.g. '-rts&dtr,rts:rts'");
  shown_default(cmd->add_option("--bootloader-parity", o->bootloader_parity, "Parity for the bootloader")
                    ->check(CLI::IsMember({"none", "even"})),
                "even; none on a pseudo-terminal");
  cmd->add_flag("--no-start", o->no_start, "Stay in the bootloader after verifying");
  cmd->add_flag("--no-confirm", o->no_confirm, "Do not check the new firmware's version over the protocol");
  cmd->add_flag("--unprotect", o->unprotect,
                "If the chip is read-protected, lift the protection first: that MASS-ERASES the whole flash "
                "(asks to type 'erase')");
  cmd->add_flag("--yes", o->yes, "Confirm --unprotect without asking");
  cmd->add_flag("--dry-run", o->dry_run, "Check the image and say what would be flashed; open no port");
  cmd->add_flag("--json", o->json_output, "Print the result as JSON");
  examples(cmd, {"goniocal flash --port /dev/goniocal-rig                 # the installed goniocal-firmware image",
                 "goniocal flash --dry-run                                # which image, which sectors; flashes nothing",
                 "goniocal flash goniocal-fw-stm32f4.elf --port /dev/ttyUSB0",
                 "goniocal flash fw.bin --port /dev/ttyUSB0 --entry none     # BOOT0 held high, board reset",
                 "goniocal flash fw.hex --port /dev/ttyUSB0 --lines '-rts&dtr,rts:rts'",
                 "goniocal flash fw.elf --port /dev/ttyUSB0 --unprotect      # a read-protected chip (erases it)"});
  cmd->callback([o, &exit_code] {
    if (!o->lines.empty()) {
      flash::parse_entry_sequence(o->lines);  // a bad sequence is a usage error before anything happens
      o->entry = "lines";
    } else if (o->entry == "lines") {
      throw Error(ErrorKind::usage, "--entry lines needs --lines SEQUENCE (e.g. '-rts&dtr,rts:rts')");
    }
    if (!o->dry_run) o->rig.port = transport::resolve_port(o->rig.port);  // --port auto
    run_flash(*o);
    exit_code = 0;
  });
}

}  // namespace goniocal::cli
