// `goniocal pattern`, `goniocal chessboard detect`, `goniocal chessboard calibrate` (issue 7).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <chrono>
#include <nlohmann/json.hpp>

#include "calib/result.h"
#include "calib/writer.h"
#include "chessboard/calibrate.h"
#include "chessboard/detect.h"
#include "chessboard/pattern.h"
#include "chessboard/render.h"
#include "cli/commands.h"
#include "cli/style.h"
#include "io/atomic_file.h"
#include "io/error.h"
#include "io/verbosity.h"
#include "imageio/image_codec.h"

namespace goniocal::cli {

namespace {

void add_pattern_command(CLI::App& app, int& exit_code) {
  struct Options {
    std::string output = "board.svg";
    int rows = 5, cols = 6;
    double square_mm = 40.0;
    std::string page = "A3";
    std::string charuco;
    bool pdf = false;
  };
  auto opts = std::make_shared<Options>();
  auto* cmd = app.add_subcommand(
      "pattern",
      "Write the printable improved chessboard (or a ChArUco board with --charuco): an SVG in millimetres, "
      "board.json beside it (corner ids and positions, origin mark, bars or markers) and optionally a PDF");
  cmd->add_option("-o,--output", opts->output, "SVG file to write (board.json goes beside it)")
      ->capture_default_str();
  cmd->add_option("--rows", opts->rows, "squares along the board's height")->capture_default_str();
  cmd->add_option("--cols", opts->cols, "squares along the board's width (line L runs along it)")
      ->capture_default_str();
  cmd->add_option("--square-mm", opts->square_mm, "side of one square in millimetres")
      ->capture_default_str()
      ->check(positive());
  cmd->add_option("--page", opts->page, "A3, A4 or WIDTHxHEIGHT in mm (turned to fit)")
      ->capture_default_str();
  cmd->add_flag("--pdf", opts->pdf, "also write a PDF beside the SVG (the same drawing and page)");
  cmd->add_option("--charuco", opts->charuco,
                  "write a ChArUco board instead: COLSxROWS:SQUARE_MM:MARKER_MM[:DICT] (squares; DICT e.g. "
                  "DICT_4X4_50, the default); corner ids as OpenCV numbers them");
  examples(cmd, {"goniocal pattern -o board.svg --pdf              # 6x5 squares of 40 mm on A3",
                 "goniocal pattern -o small.svg --cols 9 --rows 7 --square-mm 20 --page A4",
                 "goniocal pattern -o charuco.svg --charuco 8x6:30:22"});
  cmd->callback([opts, &exit_code] {
    refuse_stdout(opts->output, "-o", "pattern writes board.json (and the PDF) beside the SVG");
    // Both kinds of board go through one drawing: the SVG, the PDF and the JSON beside them.
    const chessboard::PageSize page = chessboard::parse_page_size(opts->page);
    chessboard::PageDrawing drawing;
    std::string json_text, summary;
    char buf[240];
    if (!opts->charuco.empty()) {
      const chessboard::CharucoBoard board = chessboard::parse_charuco_board(opts->charuco, "--charuco");
      drawing = chessboard::charuco_drawing(board, page);
      json_text = chessboard::charuco_json(board, page);
      std::snprintf(buf, sizeof buf, "ChArUco %dx%d squares of %g mm, markers %g mm %s, %d corners", board.cols, board.rows,
                    board.square_mm, board.marker_mm, board.dictionary.c_str(), board.corner_count());
    } else {
      const chessboard::ImprovedBoard board{opts->cols, opts->rows, opts->square_mm};
      const chessboard::PagedBoard paged = chessboard::place_on_page(board, page);
      drawing = chessboard::page_drawing(paged);
      json_text = chessboard::pattern_json(paged);
      std::snprintf(buf, sizeof buf, "%dx%d squares of %g mm, %d corners", board.cols, board.rows, board.square_mm,
                    board.corner_count());
    }
    summary = buf;
    if (const double margin = drawing.board_margin_mm(); margin < chessboard::kSheetMarginMm - 1e-9) {
      // The board itself may come closer to the edge (the published 6x5 board of 40 mm on A3: 8.5 mm).
      io::info("the board comes %.1f mm from the page's edge (less than %g mm): a printer that cannot print that "
               "close clips it; a larger --page or smaller squares leave more",
               margin, chessboard::kSheetMarginMm);
    }
    if (!drawing.marks_note.empty()) io::info("%s", drawing.marks_note.c_str());
    std::filesystem::path svg = opts->output;
    std::filesystem::path json = svg.parent_path() / (svg.stem().string() + ".json");
    io::write_file_atomically(svg, chessboard::drawing_svg(drawing));
    io::write_file_atomically(json, json_text);
    std::printf("wrote %s and %s", svg.c_str(), json.c_str());
    if (opts->pdf) {
      std::filesystem::path pdf = svg;
      pdf.replace_extension(".pdf");
      io::write_file_atomically(pdf, chessboard::drawing_pdf(drawing));
      std::printf(" and %s", pdf.c_str());
    }
    std::printf(" (%s, page %g x %g mm)\n", summary.c_str(), drawing.width_mm, drawing.height_mm);
    exit_code = 0;
  });
}

chessboard::Refinement parse_refinement(const std::string& text) {
  if (text == "edge") return chessboard::Refinement::edge_model;
  if (text == "forstner") return chessboard::Refinement::forstner;
  throw Error(ErrorKind::usage, "--refinement: expected edge or forstner, got '" + text + "'");
}

nlohmann::ordered_json corner_json(const chessboard::DetectedCorner& c, bool with_id) {
  nlohmann::ordered_json j;
  if (with_id) j["id"] = c.id;
  j["x"] = c.position.x;
  j["y"] = c.position.y;
  if (c.sigma > 0) j["sigma"] = c.sigma;
  return j;
}

// One image's result in the documented form: {image, status, reason, corners, origin, bars}.
nlohmann::ordered_json detection_json(const std::string& image, const chessboard::Detection& det,
                                      const std::string& status, double millis) {
  nlohmann::ordered_json j;
  j["image"] = image;
  j["status"] = status;
  j["reason"] = det.reason;
  nlohmann::ordered_json corners = nlohmann::ordered_json::array();
  for (const auto& c : det.corners) corners.push_back(corner_json(c, true));
  j["corners"] = corners;
  j["origin"] = det.origin ? corner_json(*det.origin, false) : nlohmann::ordered_json();
  nlohmann::ordered_json bars = nlohmann::ordered_json::array();
  for (const auto& b : det.bars) {
    cv::Point2f v[4];
    b.rect.points(v);
    nlohmann::ordered_json pts = nlohmann::ordered_json::array();
    for (const auto& p : v) pts.push_back({p.x, p.y});
    bars.push_back({{"name", b.name}, {"centre", {b.rect.center.x, b.rect.center.y}}, {"corners", pts}});
  }
  j["bars"] = bars;
  if (det.order_ambiguous) j["order_ambiguous"] = true;
  if (det.partial) j["partial"] = true;
  if (!det.note.empty()) j["note"] = det.note;
  if (!det.refinement.empty()) {
    j["refinement"] = det.refinement;  // ChArUco: the others keep OpenCV's cornerSubPix positions
    j["refined_corners"] = det.refined_corners;
  }
  j["milliseconds"] = millis;
  return j;
}

void add_detect_command(CLI::App& parent, int& exit_code) {
  struct Options {
    std::vector<std::string> images;
    std::string board = "improved";
    std::string refinement = "edge";
    std::string output;
    bool json = false;
  };
  auto opts = std::make_shared<Options>();
  auto* cmd = parent.add_subcommand("detect", "Find and number the board's corners in images");
  cmd->add_option("images", opts->images, "image files (8- or 16-bit grey or colour)")->required();
  cmd->add_option("--board", opts->board,
                  "improved[:COLSxROWS[:SQUARE_MM]] (squares), plain:COLSxROWS[:SQUARE_MM] "
                  "(inner corners) or charuco:COLSxROWS:SQUARE_MM:MARKER_MM[:DICT] (squares)")
      ->capture_default_str();
  cmd->add_option("--refinement", opts->refinement, "sub-pixel method: edge or forstner")
      ->capture_default_str();
  cmd->add_option("-o,--output", opts->output, "write the JSON here instead of stdout (-: stdout)");
  cmd->add_flag("--json", opts->json, "print JSON (always when -o is given)");
  examples(cmd, {"goniocal chessboard detect img*.png", "goniocal chessboard detect left*.jpg --board plain:9x6 --json",
                 "goniocal chessboard detect img*.png -o corners.json"});
  cmd->callback([opts, &exit_code] {
    chessboard::BoardSpec board = chessboard::parse_board_spec(opts->board);
    chessboard::DetectorOptions options;
    options.refinement = parse_refinement(opts->refinement);
    nlohmann::ordered_json all = nlohmann::ordered_json::array();
    bool unreadable = false;
    for (const std::string& path : opts->images) {
      chessboard::Detection det;
      std::string status;
      auto start = std::chrono::steady_clock::now();
      try {
        cv::Mat image = chessboard::load_grey_image(path);
        det = chessboard::detect_board(image, board, options);
        status = det.ok ? "ok" : "rejected";
      } catch (const Error& e) {
        if (e.kind() != ErrorKind::bad_input) throw;
        det.reason = e.what();
        status = "error";
        unreadable = true;
      }
      double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
      all.push_back(detection_json(path, det, status, ms));
      if (!opts->json && opts->output.empty()) {
        std::string refined;
        if (!det.refinement.empty() && det.ok)
          refined = ", " + std::to_string(det.refined_corners) + " refined by " + det.refinement;
        std::printf("%s: %s%s%s (%zu corners%s, %.0f ms)\n", path.c_str(), status.c_str(),
                    det.reason.empty() ? "" : ": ", det.reason.c_str(), det.corners.size(), refined.c_str(), ms);
      }
    }
    std::string text = all.dump(2) + "\n";
    if (!opts->output.empty()) {
      write_output(opts->output, text);
    } else if (opts->json) {
      std::fputs(text.c_str(), stdout);
    }
    exit_code = unreadable ? static_cast<int>(ErrorKind::bad_input) : 0;
  });
}

void add_calibrate_command(CLI::App& parent, int& exit_code);

// `goniocal chessboard render`: the renderer the tests and benchmarks use (chessboard/render.h),
// for a person: a synthetic photo of any board through a calibrated or a nominal camera.
void add_render_command(CLI::App& parent, int& exit_code) {
  struct Options {
    std::string output = "view.png";
    std::string board = "improved";
    std::string camera;
    std::string size = "2048x2048";
    double pixel_pitch_um = 5.5, focal_mm = 25.0;
    double distance_mm = 0;
    std::vector<double> rotation_deg = {0, 0, 0}, offset_mm = {0, 0};
    double blur_px = 0, noise = 0;
    unsigned seed = 1;
    std::string truth;
  };
  auto opts = std::make_shared<Options>();
  auto* cmd = parent.add_subcommand(
      "render", "A synthetic photo of a board through a camera (exact area-sampled rendering), and where its corners are");
  cmd->add_option("-o,--output", opts->output, "image to write: .png, .tif or .pgm (-: PNG on stdout)")
      ->capture_default_str();
  cmd->add_option("--board", opts->board, "as for detect (plain:COLSxROWS without a size: 25 mm squares)")
      ->capture_default_str();
  cmd->add_option("--camera", opts->camera,
                  "a RESULT.json whose camera (goniocal's model and image size) takes the photo; without it, a "
                  "distortion-free camera of --image-size, --pixel-pitch-um and --focal-mm")
      ->check(CLI::ExistingFile);
  cmd->add_option("--image-size", opts->size, "WxH in pixels (without --camera)")->capture_default_str();
  cmd->add_option("--pixel-pitch-um", opts->pixel_pitch_um, "pixel pitch (without --camera)")
      ->capture_default_str()
      ->check(positive());
  cmd->add_option("--focal-mm", opts->focal_mm, "focal length (without --camera)")->capture_default_str()->check(positive());
  shown_default(cmd->add_option("--distance-mm", opts->distance_mm, "the paper's centre ahead of the camera")
                    ->check(positive()),
                "the paper spans 70 % of the image");
  cmd->add_option("--rotation-deg", opts->rotation_deg, "the board turned about x, y, z from facing the camera (Rz Ry Rx)")
      ->expected(3)
      ->capture_default_str()
      ->check(within(-180, 180));
  cmd->add_option("--offset-mm", opts->offset_mm, "the paper's centre moved across the optical axis, x y")
      ->expected(2)
      ->capture_default_str()
      ->check(within(-1e5, 1e5));
  cmd->add_option("--blur", opts->blur_px, "Gaussian blur of the optics, sigma in pixels")->capture_default_str()->check(non_negative());
  cmd->add_option("--noise", opts->noise, "additive Gaussian noise, sigma in grey levels")->capture_default_str()->check(non_negative());
  cmd->add_option("--seed", opts->seed, "of the noise")->capture_default_str();
  cmd->add_option("--truth", opts->truth,
                  "also write the true corners as JSON ({board, image_width, image_height, corners [{id, x, y}] in "
                  "the image, origin}), pixel centres at integers as detect reports them");
  examples(cmd, {"goniocal chessboard render -o view.png --rotation-deg 20 -15 10 --truth truth.json",
                 "goniocal chessboard render -o left.png --board plain:9x6:25 --camera RESULT.json --blur 0.8 --noise 2",
                 "goniocal chessboard render -o - --board charuco:5x7:40:30 --image-size 1280x960 > charuco.png"});
  cmd->callback([opts, &exit_code] {
    const chessboard::BoardSpec board = chessboard::parse_board_spec(opts->board);
    model::Intrinsics intrinsics;
    cv::Size size;
    if (!opts->camera.empty()) {
      const calib::CalibrationResult camera = calib::read_result_json(opts->camera);
      if (camera.camera.width <= 0 || camera.camera.height <= 0) {
        throw Error(ErrorKind::bad_input, opts->camera + ": the calibration names no image size");
      }
      intrinsics = camera.intrinsics;
      size = {camera.camera.width, camera.camera.height};
    } else {
      int w = 0, h = 0;
      char x = 0;
      std::istringstream in(opts->size);
      if (!(in >> w >> x >> h) || x != 'x' || !in.eof() || w <= 0 || h <= 0 || w > 20000 || h > 20000) {
        throw Error(ErrorKind::usage, "--image-size '" + opts->size + "': expected WxH up to 20000x20000, e.g. 2048x2048");
      }
      size = {w, h};
      intrinsics = model::nominal_intrinsics(w, h, opts->pixel_pitch_um, opts->focal_mm);
    }
    chessboard::BoardPose pose;
    pose.distance_mm = opts->distance_mm;
    pose.rotation_deg = {opts->rotation_deg[0], opts->rotation_deg[1], opts->rotation_deg[2]};
    pose.offset_mm = {opts->offset_mm[0], opts->offset_mm[1]};
    chessboard::RenderStyle style;
    style.blur_sigma = opts->blur_px;
    style.noise_sigma = opts->noise;
    style.seed = opts->seed;
    const chessboard::BoardPhoto photo = chessboard::render_board_photo(board, intrinsics, size, pose, style);

    nlohmann::ordered_json corners = nlohmann::ordered_json::array();
    const cv::Rect2d image(-0.5, -0.5, size.width, size.height);
    for (size_t id = 0; id < photo.corners.size(); ++id) {
      const cv::Point2d& c = photo.corners[id];
      if (std::isfinite(c.x) && image.contains(c)) corners.push_back({{"id", id}, {"x", c.x}, {"y", c.y}});
    }
    if (!opts->truth.empty()) {
      nlohmann::ordered_json truth;
      truth["board"] = board.text();
      truth["image_width"] = size.width;
      truth["image_height"] = size.height;
      truth["distance_mm"] = photo.distance_mm;
      truth["corners"] = corners;
      truth["origin"] = photo.origin ? nlohmann::ordered_json{{"x", photo.origin->x}, {"y", photo.origin->y}}
                                     : nlohmann::ordered_json();
      write_output(opts->truth, truth.dump(2) + "\n");
    }
    if (is_stdout(opts->output)) {
      write_output(opts->output, imageio::encode_png(photo.image));
    } else {
      imageio::write_image(opts->output, photo.image);
      std::printf("wrote %s (%dx%d, %s at %.0f mm, %zu of %d corners in the image)\n", opts->output.c_str(), size.width,
                  size.height, board.text().c_str(), photo.distance_mm, corners.size(), board.corner_count());
    }
    exit_code = 0;
  });
}

}  // namespace

void add_chessboard_commands(CLI::App& app, int& exit_code) {
  add_pattern_command(app, exit_code);
  auto* chessboard = app.add_subcommand("chessboard", "Detect and calibrate from chessboards");
  chessboard->require_subcommand(1);
  add_detect_command(*chessboard, exit_code);
  add_calibrate_command(*chessboard, exit_code);
  add_render_command(*chessboard, exit_code);
  examples(chessboard, {"goniocal chessboard detect img*.png", "goniocal chessboard calibrate img*.png -o RESULT.json",
                        "goniocal chessboard render -o view.png --rotation-deg 20 -15 10"});
}

}  // namespace goniocal::cli

namespace goniocal::cli {
namespace {

void add_calibrate_command(CLI::App& parent, int& exit_code) {
  struct Options {
    std::vector<std::string> images;
    std::string board = "improved";
    std::string output = "RESULT.json";
    std::string solver = "ceres";
    std::string report;
    bool no_report = false, free_b = false, keep_failed = false;
    double pixel_pitch_um = 0, focal_mm = 0;
    std::string export_opencv, export_mrcal;
    bool json = false;
  };
  auto opts = std::make_shared<Options>();
  auto* cmd = parent.add_subcommand(
      "calibrate", "Zhang calibration from board images: RESULT.json like the rotary solver's, and its report");
  cmd->add_option("images", opts->images, "image files of the board")->required();
  cmd->add_option("--board", opts->board, "as for detect; the square size is needed")
      ->capture_default_str();
  cmd->add_option("-o,--output", opts->output, "RESULT.json to write")->capture_default_str();
  cmd->add_option("--solver", opts->solver,
                  "ceres: bundle adjustment of goniocal's camera model (OpenCV's solve as the start); "
                  "opencv: calibrateCamera alone, for comparison")
      ->capture_default_str();
  cmd->add_flag("--free-b", opts->free_b,
                "ceres: try b1 and b2 free (each held when the views cannot separate it from the other parameters)");
  shown_default(cmd->add_option("--report", opts->report, "directory for the plots and report.md"), "report/ beside -o");
  cmd->add_flag("--no-report", opts->no_report, "write no plots");
  cmd->add_flag("--keep-failed", opts->keep_failed,
                "write RESULT.json (marked failed, no exports) even when the calibration fails its checks (exit 8)");
  cmd->add_option("--pixel-pitch-um", opts->pixel_pitch_um, "pixel pitch, for RESULT.json's camera (optional)")
      ->check(positive());
  cmd->add_option("--focal-mm", opts->focal_mm, "nominal focal length, for RESULT.json's camera (optional)")
      ->check(positive());
  cmd->add_option("--export-opencv", opts->export_opencv, "also write an OpenCV FileStorage YAML");
  cmd->add_option("--export-mrcal", opts->export_mrcal, "also write a mrcal .cameramodel");
  cmd->add_flag("--json", opts->json, "print RESULT.json to stdout too");
  examples(cmd, {"goniocal chessboard calibrate img*.png -o RESULT.json",
                 "goniocal chessboard calibrate left*.jpg --board plain:9x6:25 -o RESULT.json --export-opencv camera.yaml"});
  cmd->callback([opts, &exit_code] {
    refuse_stdout(opts->output, "-o", "calibrate writes the report and exports beside RESULT.json (--json prints it)");
    chessboard::BoardSpec board = chessboard::parse_board_spec(opts->board);
    chessboard::ZhangOptions options;
    options.solver = chessboard::parse_zhang_solver(opts->solver);
    options.allow_b = opts->free_b;
    options.pixel_pitch_um = opts->pixel_pitch_um;
    options.focal_mm = opts->focal_mm;
    std::vector<chessboard::CalibrationView> views;
    std::vector<std::string> skipped;
    for (const std::string& path : opts->images) {
      cv::Mat image = chessboard::load_grey_image(path);
      chessboard::Detection det = chessboard::detect_board(image, board);
      if (!det.ok) {
        skipped.push_back(path + ": " + det.reason);
        std::fprintf(stderr, "view skipped: %s: %s\n", path.c_str(), det.reason.c_str());
        continue;
      }
      views.push_back({std::filesystem::path(path).filename().string(), image.size(), det.corners});
    }
    if (views.size() < chessboard::kMinCalibrationViews) {
      std::string text = "chessboard calibrate: the board was found in " + std::to_string(views.size()) + " of the " +
                         std::to_string(opts->images.size()) + " image" + (opts->images.size() == 1 ? "" : "s") +
                         " given; at least " + std::to_string(chessboard::kMinCalibrationViews) + " views are needed";
      for (const std::string& s : skipped) text += "; skipped " + s;
      throw Error(ErrorKind::solve_failed, text);
    }
    chessboard::ZhangCalibration cal;
    try {
      cal = chessboard::calibrate_zhang(views, board, options);
    } catch (const Error& e) {
      std::string text = e.what();
      for (const std::string& s : skipped) text += "; skipped " + s;
      throw Error(e.kind(), text);
    }
    calib::CalibrationResult& result = cal.result;
    for (const std::string& s : skipped) result.warnings.push_back("view skipped: " + s);
    for (const std::string& path : opts->images) calib::add_input(result, "image", path);
    std::filesystem::path report_dir;
    if (!opts->no_report)
      report_dir = opts->report.empty() ? std::filesystem::path(opts->output).parent_path() / "report" : std::filesystem::path(opts->report);
    calib::CalibrationOutputs outputs{opts->output, opts->export_opencv, opts->export_mrcal, report_dir};
    outputs.keep_failed = opts->keep_failed;
    outputs.what_to_check = "the board (--board: its kind, COLSxROWS and square size), the images and, when given, "
                            "--pixel-pitch-um and --focal-mm";
    const calib::WrittenCalibration written = calib::write_calibration(result, outputs);
    std::string report_line;
    if (!written.report_summary.empty())
      report_line = "wrote " + written.report_summary.string() + " (" + std::to_string(written.report_plots) + " plots)\n";
    if (opts->json) {
      std::fputs(calib::result_to_json(result).c_str(), stdout);
    } else {
      std::printf("%s: %zu views (%zu skipped), ax %.3f ay %.3f u0 %.3f v0 %.3f k1 %.5f, RMS u %.4f v %.4f px\n",
                  result.model.c_str(), views.size(), skipped.size(), result.intrinsics[model::ax],
                  result.intrinsics[model::ay], result.intrinsics[model::u0], result.intrinsics[model::v0],
                  result.intrinsics[model::k1], result.rms_u_px, result.rms_v_px);
      for (const auto& v : cal.views) {
        std::printf("  %s: RMS %.4f px%s\n", v.name.c_str(), v.rms_px, v.outlier ? " (outlier, left out)" : "");
      }
      std::printf("wrote %s\n%s", opts->output.c_str(), report_line.c_str());
    }
    exit_code = 0;
  });
}

}  // namespace
}  // namespace goniocal::cli
