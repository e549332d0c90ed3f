// The `goniocal` commands of the area, run as a real process: pattern, chessboard detect,
// chessboard calibrate, and their answers to bad input.
#include <gtest/gtest.h>

#include <algorithm>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <sys/wait.h>

#include "imageio/image_codec.h"
#include "scenes.h"

namespace goniocal::chessboard {
namespace {

namespace fs = std::filesystem;

struct CommandResult {
  int code = -1;
  std::string out;
};

CommandResult goniocal(const std::string& args) {
  std::string cmd = std::string(GONIOCAL_BINARY_DIR) + "/host/cli/goniocal " + args +
                    (args.find("2>") == std::string::npos ? " 2>/dev/null" : "");
  CommandResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir = fs::temp_directory_path() / ("goniocal_chessboard_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
  fs::path dir;
};

TEST_F(Cli, PatternWritesSvgJsonAndPdf) {
  CommandResult r = goniocal("pattern -o " + (dir / "board.svg").string() + " --pdf");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir / "board.svg"));
  EXPECT_TRUE(fs::exists(dir / "board.pdf"));
  std::ifstream in(dir / "board.json");
  auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["corners"].size(), 20u);
  EXPECT_EQ(goniocal("pattern -o " + (dir / "x.svg").string() + " --page B9").code, 2);
  EXPECT_EQ(goniocal("pattern -o " + (dir / "x.svg").string() + " --square-mm 90 --page A4").code, 3);
}

TEST_F(Cli, DetectPrintsIdsAndNamesBadFiles) {
  ImprovedBoard board;
  RenderStyle style;
  style.blur_sigma = 1.0, style.noise_sigma = 2.0;
  testing::Scene scene = testing::render_improved(board, {900, 700}, 50, 123, 30, 40, style);
  imageio::write_image((dir / "board.png").string(), scene.image);
  std::ofstream(dir / "notes.png") << "not an image";
  CommandResult r = goniocal("chessboard detect --json " + (dir / "board.png").string() + " " + (dir / "notes.png").string());
  EXPECT_EQ(r.code, 3);  // one file was not an image
  auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 2u);
  EXPECT_EQ(j[0]["status"], "ok");
  ASSERT_EQ(j[0]["corners"].size(), 20u);
  for (std::size_t i = 0; i < 20; ++i) {
    EXPECT_EQ(j[0]["corners"][i]["id"], i);
    cv::Point2d p(j[0]["corners"][i]["x"], j[0]["corners"][i]["y"]);
    EXPECT_LT(cv::norm(p - scene.corners[i]), 0.1);
  }
  EXPECT_EQ(j[0]["bars"].size(), 4u);
  EXPECT_TRUE(j[0]["origin"].contains("x"));
  EXPECT_EQ(j[1]["status"], "error");
  EXPECT_NE(j[1]["reason"].get<std::string>().find("notes.png"), std::string::npos);
}

TEST_F(Cli, CalibrateWritesTheSolverResultKeys) {
  ImprovedBoard board;
  PinholeCamera cam;
  cam.fx = 700, cam.fy = 700, cam.cx = 399.5, cam.cy = 299.5, cam.k1 = -0.05;
  RenderStyle style;
  style.blur_sigma = 0.8, style.noise_sigma = 1, style.supersampling = 4;
  const double poses[][6] = {{0.2, -0.1, 0.1, -150, -100, 900}, {-0.3, 0.2, 1.2, -120, -80, 950},
                             {0.1, 0.4, 2.5, -160, -90, 1000},  {0.45, 0.0, -0.4, -140, -110, 850},
                             {-0.2, -0.45, 3.0, -110, -60, 980}, {0.3, 0.3, -2.0, -170, -70, 1050}};
  std::string files;
  for (std::size_t i = 0; i < 6; ++i) {
    const auto& p = poses[i];
    auto view = std::make_shared<CameraView>(cam, cv::Vec3d(p[0], p[1], p[2]), cv::Vec3d(p[3], p[4], p[5]), 40.0);
    cv::Mat image = render_scene({800, 600}, {SceneBoard{printed_shape(board), view, true}}, style);
    fs::path f = dir / ("view" + std::to_string(i) + ".png");
    imageio::write_image(f.string(), image);
    files += " " + f.string();
  }
  fs::path result = dir / "RESULT.json";
  CommandResult r = goniocal("chessboard calibrate" + files + " -o " + result.string() + " --export-opencv " +
                   (dir / "cam.yaml").string() + " --export-mrcal " + (dir / "cam.cameramodel").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir / "cam.cameramodel"));
  std::ifstream in(result);
  auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["model"], "zhang");
  EXPECT_NEAR(j["intrinsics"]["ax"].get<double>(), 700, 3);
  EXPECT_TRUE(j["std"]["ax"].is_number());  // from the bundle adjustment's covariance
  // b1 is held unless --free-b; b2 is tried free by default and held only when the views
  // cannot separate it (the degeneracy test).
  const auto held = j["held"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(held.begin(), held.end(), "b1"), held.end()) << j["held"];
  EXPECT_TRUE(j.contains("residuals"));
  EXPECT_TRUE(j.contains("rms_px"));
  EXPECT_TRUE(fs::exists(dir / "cam.yaml"));
  // The report beside RESULT.json: the board-view figures instead of the table's.
  for (const char* plot : {"coverage.png", "residuals_image.png", "view_rms.png", "distortion.png", "uncertainty.png", "report.md"})
    EXPECT_TRUE(fs::exists(dir / "report" / plot)) << plot;
  EXPECT_FALSE(fs::exists(dir / "report" / "residuals_table.png"));
  // Given no pixel pitch or lens, the report does not invent them.
  std::ifstream md_file(dir / "report" / "report.md");
  const std::string md((std::istreambuf_iterator<char>(md_file)), std::istreambuf_iterator<char>());
  EXPECT_NE(md.find("camera 800x600."), std::string::npos) << md.substr(0, 300);
  EXPECT_EQ(md.find(" um pixels"), std::string::npos);
  EXPECT_EQ(md.find(" mm lens"), std::string::npos);
  // Traceable: every image the calibration read, by hash, and the command that made it.
  EXPECT_EQ(j["format"], "goniocal-result");
  ASSERT_EQ(j["inputs"].size(), 6u);
  EXPECT_EQ(j["inputs"][0]["role"], "image");
  EXPECT_EQ(j["inputs"][0]["path"], (dir / "view0.png").string());
  EXPECT_EQ(j["inputs"][0]["sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(j["command_line"][1], "chessboard");
  // OpenCV's solve on the same views, compared with one command.
  fs::path opencv = dir / "OPENCV.json";
  r = goniocal("chessboard calibrate" + files + " --solver opencv --no-report -o " + opencv.string());
  ASSERT_EQ(r.code, 0) << r.out;
  r = goniocal("compare --json " + result.string() + " " + opencv.string());
  ASSERT_EQ(r.code, 0) << r.out;
  auto c = nlohmann::json::parse(r.out);
  EXPECT_GT(c["n_samples"].get<int>(), 0);
  EXPECT_LT(c["rms_px"].get<double>(), 1.0);
}

TEST_F(Cli, CharucoPatternAndDetect) {
  CommandResult r =
      goniocal("pattern --charuco 5x7:40:30:DICT_4X4_50 --page A4 --pdf -o " + (dir / "charuco.svg").string());
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir / "charuco.svg"));
  std::ifstream pdf_file(dir / "charuco.pdf", std::ios::binary);
  const std::string pdf((std::istreambuf_iterator<char>(pdf_file)), std::istreambuf_iterator<char>());
  EXPECT_EQ(pdf.rfind("%PDF-1.4", 0), 0u);
  EXPECT_NE(pdf.find("/MediaBox [0 0 595.2756 841.8898]"), std::string::npos);  // A4 portrait
  std::ifstream in(dir / "charuco.json");
  auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["kind"], "charuco");
  EXPECT_EQ(j["corners"].size(), 24u);
  EXPECT_EQ(goniocal("pattern --charuco 5x7:40:45 -o " + (dir / "x.svg").string()).code, 2);
  EXPECT_EQ(goniocal("pattern --charuco 5x7:40:30 --page 100x100 -o " + (dir / "x.svg").string()).code, 3);

  const CharucoBoard board = parse_charuco_board("5x7:40:30", "--board");
  SceneBoard sb{printed_shape(board),
                std::make_shared<HomographyView>(make_board_homography({0, 0, 5, 7}, {450, 400}, 85, 200, 30, 10)), true};
  RenderStyle style;
  style.blur_sigma = 0.8, style.noise_sigma = 1, style.supersampling = 4;
  imageio::write_image((dir / "charuco.png").string(), render_scene({900, 800}, {sb}, style));
  const std::vector<cv::Point2d> truth = true_corners(sb);
  r = goniocal("chessboard detect --json --board charuco:5x7:40:30 " + (dir / "charuco.png").string());
  ASSERT_EQ(r.code, 0) << r.out;
  auto d = nlohmann::json::parse(r.out);
  ASSERT_EQ(d[0]["status"], "ok");
  ASSERT_EQ(d[0]["corners"].size(), 24u);
  for (const auto& c : d[0]["corners"])
    EXPECT_LT(cv::norm(cv::Point2d(c["x"], c["y"]) - truth[c["id"].get<std::size_t>()]), 0.1);
  EXPECT_FALSE(d[0].contains("partial"));
  EXPECT_EQ(d[0]["refinement"], "edge-model");
  EXPECT_EQ(d[0]["refined_corners"], 24);
}

TEST_F(Cli, CalibrateErrorsNameTheFiles) {
  std::ofstream(dir / "notes.png") << "not an image";
  imageio::write_image((dir / "blank.png").string(), cv::Mat(600, 800, CV_8UC1, cv::Scalar(128)));
  CommandResult r = goniocal("chessboard calibrate " + (dir / "notes.png").string() + " -o " + (dir / "x.json").string() +
                             " 2>&1 >/dev/null");
  EXPECT_EQ(r.code, 3);
  EXPECT_NE(r.out.find("notes.png"), std::string::npos) << r.out;
  r = goniocal("chessboard calibrate " + (dir / "blank.png").string() + " " + (dir / "blank.png").string() + " -o " +
               (dir / "x.json").string() + " 2>&1 >/dev/null");
  EXPECT_EQ(r.code, 8);
  EXPECT_NE(r.out.find("the board was found in 0 of the 2 images given; at least 3 views are needed"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("skipped " + (dir / "blank.png").string() + ": no board"), std::string::npos) << r.out;
  r = goniocal("chessboard calibrate " + (dir / "blank.png").string() + " --solver lm -o " + (dir / "x.json").string());
  EXPECT_EQ(r.code, 2);
}

// `goniocal chessboard render`: a photo of any board through a given camera; detect finds the
// board in it with every corner where the renderer put it.
TEST_F(Cli, RenderMakesPhotosThatDetectFindsWithTheTrueCorners) {
  // A camera with distortion: the ground truth `goniocal simulate` writes is a RESULT.json.
  ASSERT_EQ(goniocal("simulate -o " + (dir / "obs.csv").string() + " --truth " + (dir / "camera.json").string() +
                     " --grid -3:3:3 --image-size 1280x960 --focal-mm 12")
                .code,
            0);
  struct Case {
    std::string args;
    size_t corners;
    double max_error_px;  // what each detector achieves on an exact render (ChArUco's tilted view: its own refinement)
  };
  const std::vector<Case> cases = {
      {"--board improved --rotation-deg 20 -15 10 --blur 0.7 --noise 2", 20, 0.1},
      {"--board plain:9x6:25 --camera " + (dir / "camera.json").string() + " --rotation-deg -25 10 -5", 54, 0.1},
      {"--board charuco:5x7:40:30 --image-size 1280x960 --focal-mm 12 --rotation-deg 0 30 90", 24, 0.25},
  };
  for (size_t k = 0; k < cases.size(); ++k) {
    const Case& c = cases[k];
    const fs::path image = dir / ("view" + std::to_string(k) + ".png"), truth = dir / ("truth" + std::to_string(k) + ".json");
    CommandResult r = goniocal("chessboard render -o " + image.string() + " --truth " + truth.string() + " " + c.args);
    ASSERT_EQ(r.code, 0) << c.args << ": " << r.out;
    std::ifstream in(truth);
    const auto t = nlohmann::json::parse(in);
    ASSERT_EQ(t["corners"].size(), c.corners) << c.args;
    const std::string board = t["board"].get<std::string>();
    CommandResult d = goniocal("chessboard detect --json --board " + board + " " + image.string());
    ASSERT_EQ(d.code, 0) << d.out;
    const auto found = nlohmann::json::parse(d.out)[0];
    ASSERT_EQ(found["status"], "ok") << c.args << ": " << found["reason"];
    ASSERT_EQ(found["corners"].size(), c.corners) << c.args;
    std::map<int, cv::Point2d> expected;
    for (const auto& e : t["corners"]) expected[e["id"].get<int>()] = {e["x"].get<double>(), e["y"].get<double>()};
    double worst = 0;
    for (const auto& f : found["corners"]) {
      const int id = f["id"].get<int>();
      ASSERT_TRUE(expected.count(id)) << c.args << ": corner id " << id;
      worst = std::max(worst, cv::norm(expected[id] - cv::Point2d(f["x"].get<double>(), f["y"].get<double>())));
    }
    EXPECT_LT(worst, c.max_error_px) << c.args << ": a corner " << worst << " px from where it was rendered";
  }
  // The image on stdout, and bad values refused naming the flag.
  CommandResult png = goniocal("chessboard render -o - --image-size 320x240");
  ASSERT_EQ(png.code, 0);
  EXPECT_EQ(png.out.substr(0, 4), "\x89PNG");
  CommandResult bad = goniocal("chessboard render -o x.png --image-size 640 2>&1");
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("--image-size"), std::string::npos) << bad.out;
  EXPECT_EQ(goniocal("chessboard render -o x.png --distance-mm -5").code, 2);
  EXPECT_EQ(goniocal("chessboard render -o x.png --camera " + (dir / "none.json").string()).code, 2);
}

// The printed target as a person prints it: a label (goniocal's version, the --board spec, the
// squares), a 100 mm check bar, margins of 10 mm around both. The SVG rendered by a browser
// (headless Chromium, 96 px per inch) still shows a board that detect finds where board.json puts
// its corners, and its check bar measures 100 mm at that resolution.
TEST_F(Cli, ThePrintedTargetHasALabelAndA100MmCheckBarThatDetectIgnores) {
  CommandResult r = goniocal("pattern -o " + (dir / "board.svg").string() + " --pdf");
  ASSERT_EQ(r.code, 0) << r.out;
  std::ifstream in(dir / "board.json");
  const auto j = nlohmann::json::parse(in);
  const std::string first_line = goniocal("--version").out.substr(0, goniocal("--version").out.find('\n'));
  const std::string version = first_line.substr(first_line.find(' ') + 1);  // "goniocal 0.1.0"
  const std::string label = j["label"].get<std::string>();
  for (const std::string& part : {"goniocal " + version, std::string("--board improved:6x5:40"), std::string("squares of 40 mm"),
                                  std::string("100 mm")}) {
    EXPECT_NE(label.find(part), std::string::npos) << part << " not in: " << label;
  }
  std::ifstream svg_in(dir / "board.svg"), pdf_in(dir / "board.pdf");
  const std::string svg((std::istreambuf_iterator<char>(svg_in)), {}), pdf((std::istreambuf_iterator<char>(pdf_in)), {});
  EXPECT_NE(svg.find(">" + label + "</text>"), std::string::npos);
  EXPECT_NE(pdf.find("(" + label + ") Tj"), std::string::npos);
  const double width = j["page"]["width_mm"].get<double>(), height = j["page"]["height_mm"].get<double>();
  const auto& bar = j["check_bar"];
  ASSERT_EQ(bar["length_mm"].get<double>(), 100.0);
  const double bx = bar["x_mm"].get<double>(), by = bar["y_mm"].get<double>();
  const double bw = bar["width_mm"].get<double>(), bh = bar["height_mm"].get<double>();
  EXPECT_DOUBLE_EQ(std::max(bw, bh), 100.0);
  EXPECT_GE(std::min({bx, by, width - bx - bw, height - by - bh}), 10.0) << "the check bar's margins";
  // The published board fills A3 but for 8.5 mm above and below: said, not hidden.
  EXPECT_DOUBLE_EQ(j["board_margin_mm"].get<double>(), 8.5);
  CommandResult warned = goniocal("pattern -o " + (dir / "b.svg").string() + " 2>&1");
  EXPECT_NE(warned.out.find("8.5 mm from the page's edge"), std::string::npos) << warned.out;
  // A board with room below it: label and bar there, 10 mm from the edges.
  ASSERT_EQ(goniocal("pattern -o " + (dir / "small.svg").string() + " --cols 6 --rows 5 --square-mm 20 --page A4").code, 0);
  std::ifstream small_in(dir / "small.json");
  const auto small = nlohmann::json::parse(small_in);
  EXPECT_FALSE(small["check_bar"]["vertical"].get<bool>());
  EXPECT_GE(small["board_margin_mm"].get<double>(), 10.0);
  EXPECT_DOUBLE_EQ(small["check_bar"]["y_mm"].get<double>() + small["check_bar"]["height_mm"].get<double>(),
                   small["page"]["height_mm"].get<double>() - 10.0);

  const std::string chromium = "/usr/bin/chromium";
  ASSERT_TRUE(fs::exists(chromium)) << "chromium renders the SVG here: install it (tools/setup)";
  constexpr double kDpi = 96.0, k = kDpi / 25.4;  // a browser's CSS pixel: 1/96 inch
  const int w = static_cast<int>(std::lround(width * k)), h = static_cast<int>(std::lround(height * k));
  const fs::path png = dir / "board.png";
  const std::string shot = chromium + " --headless --no-sandbox --disable-gpu --no-first-run --hide-scrollbars --user-data-dir=" +
                           (dir / "chromium").string() + " --window-size=" + std::to_string(w) + "," + std::to_string(h) +
                           " --screenshot=" + png.string() + " file://" + (dir / "board.svg").string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(shot.c_str()), 0) << shot;
  CommandResult d = goniocal("chessboard detect --json " + png.string());
  ASSERT_EQ(d.code, 0) << d.out;
  const auto found = nlohmann::json::parse(d.out)[0];
  ASSERT_EQ(found["status"], "ok") << found["reason"];
  ASSERT_EQ(found["corners"].size(), j["corners"].size());
  for (size_t id = 0; id < found["corners"].size(); ++id) {
    // Pixel i covers [i, i+1) CSS px; detect's pixel centres are at integers. The SVG asks for
    // crisp edges: the browser puts each on the nearest pixel boundary (up to 0.5 px away).
    EXPECT_NEAR(found["corners"][id]["x"].get<double>(), j["corners"][id]["x_mm"].get<double>() * k - 0.5, 0.6) << id;
    EXPECT_NEAR(found["corners"][id]["y"].get<double>(), j["corners"][id]["y_mm"].get<double>() * k - 0.5, 0.6) << id;
  }
  // The bar's length: where the grey profile along its middle crosses half way between paper and ink.
  const cv::Mat grey = load_grey_image(png);
  const bool vertical = bar["vertical"].get<bool>();
  const int across = static_cast<int>(std::lround((vertical ? bx + bw / 2 : by + bh / 2) * k - 0.5));
  std::vector<double> profile;
  for (int t = 0; t < (vertical ? grey.rows : grey.cols); ++t) {
    profile.push_back(vertical ? grey.at<uint8_t>(t, across) : grey.at<uint8_t>(across, t));
  }
  const double level = 127.5;
  double first = -1, last = -1;
  for (size_t t = 1; t < profile.size(); ++t) {
    const double a = profile[t - 1], b = profile[t];
    if ((a - level) * (b - level) < 0 || b == level) {
      const double at = static_cast<double>(t - 1) + (a - level) / (a - b);
      if (first < 0) first = at;
      last = at;
    }
  }
  ASSERT_GT(first, 0);
  EXPECT_NEAR((last - first) / k, 100.0, 0.3) << "the check bar: " << (last - first) << " px at " << kDpi << " dpi";
}

}  // namespace
}  // namespace goniocal::chessboard
