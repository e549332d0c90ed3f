// `goniocal cameras` (discovery) and `goniocal spot IMAGE...` (spot centroids of image files), issue 5.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "camera/camera.h"
#include "camera/grab.h"
#include "cli/commands.h"
#include "cli/style.h"
#include "imageio/image_codec.h"
#include "io/error.h"
#include "vision/image_file.h"
#include "vision/spot.h"

namespace goniocal::cli {
namespace {

nlohmann::json number_or_null(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }

void add_cameras_command(CLI::App& app, int& exit_code) {
  auto json = std::make_shared<bool>(false);
  auto* cmd = app.add_subcommand("cameras", "List the cameras Aravis (GigE Vision, USB3 Vision) and V4L2 can see");
  cmd->add_flag("--json", *json, "print a JSON array of {backend, id, vendor, model, serial, address, protocol, hardware_trigger, note}");
  examples(cmd, {"goniocal cameras", "goniocal cameras --json"});
  cmd->callback([json, &exit_code] {
    const std::vector<camera::CameraInfo> cameras = camera::list_cameras();
    if (*json) {
      nlohmann::json out = nlohmann::json::array();
      for (const auto& c : cameras)
        out.push_back({{"backend", c.backend}, {"id", c.id}, {"vendor", c.vendor}, {"model", c.model},
                       {"serial", c.serial}, {"address", c.address}, {"protocol", c.protocol},
                       {"hardware_trigger", c.hardware_trigger}, {"note", c.note}});
      std::printf("%s\n", out.dump(2).c_str());
    } else if (cameras.empty()) {
      std::printf("no camera found (Aravis discovery and /dev/video*)\n");
    } else {
      for (const auto& c : cameras)
        std::printf("%s:%s  %s %s  serial %s  %s %s%s\n", c.backend.c_str(), c.id.c_str(), c.vendor.c_str(),
                    c.model.c_str(), c.serial.c_str(), c.protocol.c_str(), c.address.c_str(),
                    c.hardware_trigger ? "" : "  (no hardware trigger)");
    }
    exit_code = 0;
  });
}

// Why find_spot gave no centre, in words, and what to try.
std::string spot_failure_reason(const vision::SpotResult& r, double min_snr) {
  if (r.flags & vision::spot_bad_frame) return "the image is not a frame this measurement can use (size or format)";
  if (r.flags & vision::spot_multiple)
    return std::to_string(r.candidates) + " spots above the minimum SNR: which one is the LED? (shield stray light)";
  if (r.flags & vision::spot_truncated) return "the spot touches the image edge, so its centre would be biased";
  char text[200];
  std::snprintf(text, sizeof text,
                "nothing reached the minimum SNR of %.3g (a dark, flat or white image: peak %.3g DN above the "
                "background, noise %.3g DN): check the exposure and --min-snr", min_snr, r.peak, r.noise);
  return text;
}

void add_spot_command(CLI::App& app, int& exit_code) {
  struct Options {
    std::vector<std::string> images;
    bool json = false;
    std::string output;
    std::string estimator = vision::to_string(vision::SpotOptions{}.estimator);
    double min_snr = vision::SpotOptions{}.min_snr;
    int full_scale = 0;
  };
  auto opts = std::make_shared<Options>();
  auto* cmd = app.add_subcommand("spot", "Measure the light spot in images: sub-pixel centre (pixel centres at "
                                         "integer coordinates), peak, SNR, size and flags");
  cmd->add_option("images", opts->images, "PNG, TIFF or PGM files, 8 or 16 bits, monochrome")->required();
  cmd->add_flag("--json", opts->json, "print a JSON array of {image, u, v, peak, snr, size, flags}");
  cmd->add_option("-o,--output", opts->output, "also write the JSON array to this file (-: stdout, instead of the text)");
  cmd->add_option("--estimator", opts->estimator, "centroid (the method's thresholded centroid), iwc or gaussian")
      ->capture_default_str()
      ->check(CLI::IsMember({"centroid", "iwc", "gaussian"}));
  cmd->add_option("--min-snr", opts->min_snr, "smallest peak/noise accepted as a spot")->capture_default_str()->check(positive());
  shown_default(cmd->add_option("--full-scale", opts->full_scale, "saturation level in DN")->check(CLI::Range(1, 65535)),
                "255 or 65535 by pixel type");
  examples(cmd, {"goniocal spot frame.png", "goniocal spot frames/*.png --json --estimator gaussian",
                 "goniocal spot frames/*.png -o spots.json"});
  cmd->callback([opts, &exit_code] {
    vision::SpotOptions options;
    options.estimator = vision::spot_estimator_from_string(opts->estimator);
    options.min_snr = opts->min_snr;
    options.full_scale = opts->full_scale;
    nlohmann::json records = nlohmann::json::array();
    std::string no_centre;  // why the last image has no centre
    for (const std::string& path : opts->images) {
      const cv::Mat image = vision::read_mono_image(path);
      if (options.full_scale > (image.depth() == CV_8U ? 255 : 65535))
        throw Error(ErrorKind::usage, path + ": --full-scale " + std::to_string(options.full_scale) +
                                          " exceeds the image's 8-bit range");
      const vision::SpotResult r = vision::find_spot(image, options);
      records.push_back({{"image", path}, {"u", number_or_null(r.u)}, {"v", number_or_null(r.v)},
                         {"peak", r.peak}, {"snr", r.snr}, {"size", r.size}, {"flags", vision::spot_flag_names(r.flags)}});
      if (!opts->json && !is_stdout(opts->output)) {
        std::string flags;
        for (const auto& f : vision::spot_flag_names(r.flags)) flags += " " + f;
        if (r.has_centre())
          std::printf("%s: u %.4f v %.4f peak %.1f snr %.1f size %.3f%s\n", path.c_str(), r.u, r.v, r.peak, r.snr,
                      r.size, flags.c_str());
        else
          std::printf("%s: no centre:%s\n", path.c_str(), flags.c_str());
      }
      no_centre = r.has_centre() ? "" : path + ": no spot centre: " + spot_failure_reason(r, options.min_snr);
    }
    if (opts->json && !is_stdout(opts->output)) std::printf("%s\n", records.dump(2).c_str());
    if (!opts->output.empty()) write_output(opts->output, records.dump(2) + "\n");
    // One image without a spot is a failed measurement; over many, each record's flags say which.
    if (opts->images.size() == 1 && !no_centre.empty()) throw Error(ErrorKind::bad_input, no_centre);
    exit_code = 0;
  });
}


// `goniocal camera grab`: one frame from any camera backend, written as an image file (issue 18).
void add_camera_grab_command(CLI::App& app, int& exit_code) {
  struct Options {
    std::string camera, output;
    double exposure_us = 0, gain_db = 0;
    double timeout_s = 5;
  };
  auto opts = std::make_shared<Options>();
  auto* group = app.add_subcommand("camera", "One camera: grab a frame");
  group->require_subcommand(1);
  examples(group, {"goniocal camera grab --camera aravis:CAM-SERIAL -o frame.png"});
  auto* cmd = group->add_subcommand("grab", "Grab one free-running frame and write it as PNG, TIFF or PGM (by the "
                                            "extension; -: PNG on stdout)");
  cmd->add_option("--camera", opts->camera, "aravis:NAME, v4l2:/dev/videoN or replay:PATH")->required();
  cmd->add_option("-o,--output", opts->output, "the image file (.png, .tif, .pgm; -: PNG on stdout)")->required();
  auto* exposure = cmd->add_option("--exposure-us", opts->exposure_us, "set the exposure first")->check(positive());
  auto* gain = cmd->add_option("--gain-db", opts->gain_db, "set the gain first")->check(non_negative());
  cmd->add_option("--timeout-s", opts->timeout_s, "how long to wait for the frame")->capture_default_str()->check(positive());
  examples(cmd, {"goniocal camera grab --camera aravis:CAM-SERIAL -o frame.png",
                 "goniocal camera grab --camera aravis:CAM-SERIAL --exposure-us 2000 -o - | display",
                 "goniocal camera grab --camera replay:night1/frames -o first.tif"});
  cmd->callback([opts, exposure, gain, &exit_code] {
    camera::CameraConfig config;
    if (*exposure) config.exposure_us = opts->exposure_us;
    if (*gain) config.gain_db = opts->gain_db;
    const camera::Frame frame = camera::grab_one(opts->camera, config, std::chrono::milliseconds(
                                                                            static_cast<long>(opts->timeout_s * 1000)));
    if (is_stdout(opts->output))
      write_output(opts->output, imageio::encode_png(frame.image));
    else
      imageio::write_image(opts->output, frame.image);
    std::fprintf(stderr, "%s: %dx%d, %d bits, frame id %llu from %s\n", opts->output.c_str(), frame.image.cols,
                 frame.image.rows, frame.bits, static_cast<unsigned long long>(frame.frame_id), opts->camera.c_str());
    exit_code = 0;
  });
}

}  // namespace

void add_camera_commands(CLI::App& app, int& exit_code) {
  add_cameras_command(app, exit_code);
  add_spot_command(app, exit_code);
  add_camera_grab_command(app, exit_code);
}

}  // namespace goniocal::cli
