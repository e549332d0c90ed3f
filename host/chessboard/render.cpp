#include "chessboard/render.h"

#include "chessboard/detect.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace goniocal::chessboard {

namespace {

constexpr int kTile = 16;

struct Segment {
  cv::Point2d a, b;
};

struct Box {
  double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
  void add(cv::Point2d p) {
    x0 = std::min(x0, p.x), y0 = std::min(y0, p.y), x1 = std::max(x1, p.x), y1 = std::max(y1, p.y);
  }
  void grow(double m) { x0 -= m, y0 -= m, x1 += m, y1 += m; }
};

// Exact test: does the segment meet the box? (Bounding boxes overlap and the box's corners are
// not all on one side of the segment's line.)
bool segment_meets_box(const Segment& s, const Box& b) {
  if (std::max(s.a.x, s.b.x) < b.x0 || std::min(s.a.x, s.b.x) > b.x1 ||
      std::max(s.a.y, s.b.y) < b.y0 || std::min(s.a.y, s.b.y) > b.y1) {
    return false;
  }
  cv::Point2d d = s.b - s.a;
  auto side = [&](double x, double y) { return d.x * (y - s.a.y) - d.y * (x - s.a.x); };
  double c[4] = {side(b.x0, b.y0), side(b.x1, b.y0), side(b.x0, b.y1), side(b.x1, b.y1)};
  bool pos = false, neg = false;
  for (double v : c) pos |= v >= 0, neg |= v <= 0;
  return pos && neg;
}

std::vector<Segment> edges_of(const SceneBoard& board) {
  std::vector<Segment> edges;
  for (const Polygon& poly : board.shape.ink) {
    for (std::size_t i = 0; i < poly.vertices.size(); ++i) {
      edges.push_back({poly.vertices[i], poly.vertices[(i + 1) % poly.vertices.size()]});
    }
  }
  if (board.paper) {
    const cv::Rect2d& p = board.shape.paper;
    cv::Point2d c[4] = {p.tl(), {p.x + p.width, p.y}, p.br(), {p.x, p.y + p.height}};
    for (int i = 0; i < 4; ++i) edges.push_back({c[i], c[(i + 1) % 4]});
  }
  return edges;
}

// Board-space box covering the image square [x0, x1] x [y0, y1] (its corners and edge midpoints
// mapped, grown by a margin for the mapping's curvature). False when part of it is unmappable.
bool board_box(const BoardView& view, double x0, double y0, double x1, double y1, Box& box) {
  cv::Point2d b;
  for (int i = 0; i <= 2; ++i) {
    for (int j = 0; j <= 2; ++j) {
      if (!view.pixel_to_board({x0 + (x1 - x0) * i / 2, y0 + (y1 - y0) * j / 2}, b)) return false;
      box.add(b);
    }
  }
  box.grow(0.05 * std::max(box.x1 - box.x0, box.y1 - box.y0) + 1e-9);
  return true;
}

// Area of the convex polygon `poly` inside the axis-aligned square [x0, x0+1] x [y0, y0+1]
// (Sutherland-Hodgman clipping against the square's four sides, then the shoelace formula).
double clipped_area(const std::vector<cv::Point2d>& poly, double x0, double y0) {
  std::vector<cv::Point2d> cur = poly, next;
  for (int side = 0; side < 4; ++side) {
    next.clear();
    auto inside = [&](cv::Point2d p) {
      switch (side) {
        case 0: return p.x >= x0;
        case 1: return p.x <= x0 + 1;
        case 2: return p.y >= y0;
        default: return p.y <= y0 + 1;
      }
    };
    auto cross = [&](cv::Point2d a, cv::Point2d b) {
      double t = side == 0 ? (x0 - a.x) / (b.x - a.x)
               : side == 1 ? (x0 + 1 - a.x) / (b.x - a.x)
               : side == 2 ? (y0 - a.y) / (b.y - a.y)
                           : (y0 + 1 - a.y) / (b.y - a.y);
      return a + (b - a) * t;
    };
    for (std::size_t i = 0; i < cur.size(); ++i) {
      cv::Point2d a = cur[i], b = cur[(i + 1) % cur.size()];
      bool ia = inside(a), ib = inside(b);
      if (ia) next.push_back(a);
      if (ia != ib) next.push_back(cross(a, b));
    }
    cur.swap(next);
    if (cur.size() < 3) return 0;
  }
  double area = 0;
  for (std::size_t i = 0; i < cur.size(); ++i) {
    const cv::Point2d &a = cur[i], &b = cur[(i + 1) % cur.size()];
    area += a.x * b.y - b.x * a.y;
  }
  return std::abs(area) / 2;
}

// A board under a homography has straight edges in the image too: its polygons are mapped once
// and every edge pixel's coverage is computed exactly by clipping. Empty when the view is not
// a homography or a polygon does not lie wholly in front of the camera.
struct ImagePolygons {
  std::vector<std::vector<cv::Point2d>> ink;
  std::vector<cv::Point2d> paper;
  bool exact = false;
};

ImagePolygons image_polygons(const SceneBoard& board) {
  ImagePolygons out;
  if (dynamic_cast<const HomographyView*>(board.view.get()) == nullptr) return out;
  auto map = [&](const std::vector<cv::Point2d>& in, std::vector<cv::Point2d>& result) {
    for (const cv::Point2d& v : in) {
      cv::Point2d p;
      if (!board.view->board_to_pixel(v, p)) return false;
      result.push_back(p);
    }
    return true;
  };
  for (const Polygon& poly : board.shape.ink) {
    out.ink.emplace_back();
    if (!map(poly.vertices, out.ink.back())) return {};
  }
  const cv::Rect2d& r = board.shape.paper;
  if (!map({r.tl(), {r.x + r.width, r.y}, r.br(), {r.x, r.y + r.height}}, out.paper)) return {};
  out.exact = true;
  return out;
}

// What one board paints over one point: nothing (-1), paper (0) or ink (1).
int paint_at(const SceneBoard& board, cv::Point2d pixel) {
  cv::Point2d b;
  if (!board.view->pixel_to_board(pixel, b)) return -1;
  if (board.shape.is_black(board.shape.board, b)) return 1;
  return board.paper && board.shape.paper.contains(b) ? 0 : -1;
}

double value_at(const std::vector<const SceneBoard*>& boards, cv::Point2d pixel,
                const RenderStyle& style) {
  double v = style.background;
  for (const SceneBoard* board : boards) {
    int paint = paint_at(*board, pixel);
    if (paint == 1) v = style.black;
    if (paint == 0) v = style.white;
  }
  return v;
}

}  // namespace

HomographyView::HomographyView(const cv::Matx33d& board_to_pixel)
    : h_(board_to_pixel), h_inv_(board_to_pixel.inv()) {}

static bool apply_homography(const cv::Matx33d& h, cv::Point2d in, cv::Point2d& out) {
  cv::Vec3d q = h * cv::Vec3d(in.x, in.y, 1.0);
  if (!(q[2] > 1e-12)) return false;
  out = {q[0] / q[2], q[1] / q[2]};
  return true;
}

bool HomographyView::board_to_pixel(cv::Point2d board, cv::Point2d& pixel) const {
  return apply_homography(h_, board, pixel);
}
bool HomographyView::pixel_to_board(cv::Point2d pixel, cv::Point2d& board) const {
  // The board must lie in front: the forward homography's w must be positive there.
  if (!apply_homography(h_inv_, pixel, board) && !apply_homography(-h_inv_, pixel, board)) {
    return false;
  }
  cv::Vec3d q = h_ * cv::Vec3d(board.x, board.y, 1.0);
  return q[2] > 0;
}

CameraView::CameraView(const PinholeCamera& camera, cv::Vec3d rvec, cv::Vec3d tvec, double square_mm)
    : params_(camera.params()), translation_(tvec), square_mm_(square_mm) {
  cv::Rodrigues(rvec, rotation_);
}

bool CameraView::board_to_pixel(cv::Point2d board, cv::Point2d& pixel) const {
  const cv::Vec3d p = rotation_ * cv::Vec3d(board.x * square_mm_, board.y * square_mm_, 0.0) + translation_;
  double uv[2];
  if (!model::opencv::project(params_.data(), p.val, uv)) return false;
  pixel = {uv[0], uv[1]};
  return true;
}

bool CameraView::pixel_to_board(cv::Point2d pixel, cv::Point2d& board) const {
  double x, y;
  model::opencv::undistort(params_, pixel.x, pixel.y, &x, &y);
  // Ray (x, y, 1) in the camera frame meets the board plane z_board = 0.
  cv::Matx33d rt = rotation_.t();
  cv::Vec3d dir = rt * cv::Vec3d(x, y, 1.0), origin = -(rt * translation_);
  if (std::abs(dir[2]) < 1e-12) return false;
  double s = -origin[2] / dir[2];
  if (!(s > 0)) return false;
  cv::Vec3d p = origin + s * dir;
  board = {p[0] / square_mm_, p[1] / square_mm_};
  return true;
}

ModelCameraView::ModelCameraView(const model::Intrinsics& intrinsics, cv::Vec3d rvec, cv::Vec3d tvec, double square_mm)
    : intrinsics_(intrinsics), translation_(tvec), square_mm_(square_mm) {
  cv::Rodrigues(rvec, rotation_);
}

bool ModelCameraView::board_to_pixel(cv::Point2d board, cv::Point2d& pixel) const {
  const cv::Vec3d p = rotation_ * cv::Vec3d(board.x * square_mm_, board.y * square_mm_, 0.0) + translation_;
  double uv[2];
  if (!model::project(intrinsics_.data(), p.val, uv)) return false;
  pixel = {uv[0], uv[1]};
  return true;
}

bool ModelCameraView::pixel_to_board(cv::Point2d pixel, cv::Point2d& board) const {
  Eigen::Vector3d ray;
  if (!model::unproject(intrinsics_, pixel.x, pixel.y, &ray)) return false;
  const cv::Matx33d rt = rotation_.t();
  const cv::Vec3d dir = rt * cv::Vec3d(ray.x(), ray.y(), ray.z()), origin = -(rt * translation_);
  if (std::abs(dir[2]) < 1e-12) return false;
  const double s = -origin[2] / dir[2];
  if (!(s > 0)) return false;
  const cv::Vec3d p = origin + s * dir;
  board = {p[0] / square_mm_, p[1] / square_mm_};
  return true;
}

std::shared_ptr<ModelCameraView> random_calibration_view(const model::Intrinsics& intrinsics, const ImprovedBoard& board,
                                                         std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  const double tilt = 0.25 + 0.37 * std::abs(u(rng)), axis = CV_PI * u(rng), roll = CV_PI * u(rng);
  cv::Matx33d r_tilt, r_roll;
  cv::Rodrigues(cv::Vec3d(tilt * std::cos(axis), tilt * std::sin(axis), 0), r_tilt);
  cv::Rodrigues(cv::Vec3d(0, 0, roll), r_roll);
  const cv::Matx33d r = r_tilt * r_roll;
  cv::Vec3d rvec;
  cv::Rodrigues(r, rvec);
  const cv::Vec3d centre(board.cols / 2.0 * board.square_mm, board.rows / 2.0 * board.square_mm, 0);
  // Drawn distance first, then y, then x (the order the first calibration_bench runs drew them in).
  const double ahead = 1250 + 60 * u(rng), oy = 50 * u(rng), ox = 50 * u(rng);
  const cv::Vec3d t = cv::Vec3d(ox, oy, ahead) - r * centre;
  return std::make_shared<ModelCameraView>(intrinsics, rvec, t, board.square_mm);
}

cv::Matx33d make_board_homography(cv::Rect2d extent, cv::Point2d centre, double scale,
                                  double roll_deg, double tilt_deg, double tilt_axis_deg,
                                  double focal_px) {
  // Board point -> plane coordinates (pixels, centred), then a rotation of the plane in space
  // seen by a pinhole camera at distance focal_px (so the centre keeps the scale).
  double r = roll_deg * CV_PI / 180, t = tilt_deg * CV_PI / 180, a = tilt_axis_deg * CV_PI / 180;
  cv::Matx33d centre_board(scale, 0, -scale * (extent.x + extent.width / 2), 0, scale,
                           -scale * (extent.y + extent.height / 2), 0, 0, 1);
  cv::Matx33d roll(std::cos(r), -std::sin(r), 0, std::sin(r), std::cos(r), 0, 0, 0, 1);
  cv::Vec3d axis(std::cos(a), std::sin(a), 0);
  cv::Matx33d tilt;
  cv::Rodrigues(axis * t, tilt);
  // Plane point (x, y) -> camera point tilt * (x, y, 0) + (0, 0, focal) -> pixel.
  cv::Matx33d plane_to_camera(tilt(0, 0), tilt(0, 1), 0, tilt(1, 0), tilt(1, 1), 0, tilt(2, 0),
                              tilt(2, 1), focal_px);
  cv::Matx33d k(focal_px, 0, centre.x, 0, focal_px, centre.y, 0, 0, 1);
  cv::Matx33d h = k * plane_to_camera * roll * centre_board;
  return h * (1.0 / h(2, 2));
}

cv::Mat render_scene_exact(cv::Size size, const std::vector<SceneBoard>& boards,
                           const RenderStyle& style) {
  cv::Mat image(size, CV_64F, cv::Scalar(style.background));
  std::vector<std::vector<Segment>> edges;
  std::vector<ImagePolygons> polygons;
  bool all_exact = true;
  for (const SceneBoard& b : boards) {
    edges.push_back(edges_of(b));
    polygons.push_back(image_polygons(b));
    all_exact &= polygons.back().exact;
  }
  const int n = std::max(1, style.supersampling);

  for (int ty = 0; ty < size.height; ty += kTile) {
    for (int tx = 0; tx < size.width; tx += kTile) {
      int tx1 = std::min(tx + kTile, size.width), ty1 = std::min(ty + kTile, size.height);
      // Which boards have an edge in this tile, and which edges.
      std::vector<const SceneBoard*> present;
      std::vector<std::vector<const Segment*>> tile_edges;
      bool tile_uniform = true;
      for (std::size_t i = 0; i < boards.size(); ++i) {
        present.push_back(&boards[i]);
        tile_edges.emplace_back();
        Box box;
        if (!board_box(*boards[i].view, tx - 0.5, ty - 0.5, tx1 - 0.5, ty1 - 0.5, box)) {
          tile_uniform = false;
          for (const Segment& s : edges[i]) tile_edges.back().push_back(&s);
          continue;
        }
        for (const Segment& s : edges[i]) {
          if (segment_meets_box(s, box)) tile_edges.back().push_back(&s);
        }
        if (!tile_edges.back().empty()) tile_uniform = false;
      }
      if (tile_uniform) {
        double v = value_at(present, {(tx + tx1 - 1) / 2.0, (ty + ty1 - 1) / 2.0}, style);
        image(cv::Range(ty, ty1), cv::Range(tx, tx1)).setTo(v);
        continue;
      }
      for (int y = ty; y < ty1; ++y) {
        auto* row = image.ptr<double>(y);
        for (int x = tx; x < tx1; ++x) {
          bool pixel_uniform = true;
          for (std::size_t i = 0; i < boards.size() && pixel_uniform; ++i) {
            if (tile_edges[i].empty()) continue;
            Box box;
            if (!board_box(*boards[i].view, x - 0.5, y - 0.5, x + 0.5, y + 0.5, box)) {
              pixel_uniform = false;
              break;
            }
            for (const Segment* s : tile_edges[i]) {
              if (segment_meets_box(*s, box)) {
                pixel_uniform = false;
                break;
              }
            }
          }
          if (pixel_uniform) {
            row[x] = value_at(present, {double(x), double(y)}, style);
            continue;
          }
          if (all_exact) {
            // Paint the boards in order with their exact ink and paper coverages.
            double v = style.background;
            for (std::size_t i = 0; i < boards.size(); ++i) {
              double ink = 0;
              for (const auto& poly : polygons[i].ink) ink += clipped_area(poly, x - 0.5, y - 0.5);
              double paper = boards[i].paper ? clipped_area(polygons[i].paper, x - 0.5, y - 0.5) : ink;
              ink = std::min(ink, 1.0);
              paper = std::clamp(paper, ink, 1.0);
              v = v * (1 - paper) + style.white * (paper - ink) + style.black * ink;
            }
            row[x] = v;
            continue;
          }
          double sum = 0;
          for (int j = 0; j < n; ++j) {
            for (int i = 0; i < n; ++i) {
              sum += value_at(present, {x - 0.5 + (i + 0.5) / n, y - 0.5 + (j + 0.5) / n}, style);
            }
          }
          row[x] = sum / (n * n);
        }
      }
    }
  }

  if (style.vignetting > 0) {
    double cx = (size.width - 1) / 2.0, cy = (size.height - 1) / 2.0;
    double r2max = cx * cx + cy * cy;
    for (int y = 0; y < size.height; ++y) {
      auto* row = image.ptr<double>(y);
      for (int x = 0; x < size.width; ++x) {
        double r2 = ((x - cx) * (x - cx) + (y - cy) * (y - cy)) / r2max;
        row[x] *= 1.0 - style.vignetting * r2;
      }
    }
  }
  if (style.blur_sigma > 0) {
    cv::GaussianBlur(image, image, cv::Size(), style.blur_sigma, style.blur_sigma,
                     cv::BORDER_REPLICATE);
  }
  if (style.noise_sigma > 0) {
    cv::Mat noise(size, CV_64F);
    cv::RNG rng(style.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, style.noise_sigma);
    image += noise;
  }
  return image;
}

cv::Mat render_scene(cv::Size size, const std::vector<SceneBoard>& boards, const RenderStyle& style) {
  cv::Mat exact = render_scene_exact(size, boards, style);
  cv::Mat out;
  exact.convertTo(out, CV_8U);  // rounds and saturates
  return out;
}

std::vector<cv::Point2d> true_corners(const SceneBoard& board) {
  std::vector<cv::Point2d> out;
  for (const cv::Point2d& c : board.shape.corners) {
    cv::Point2d p(NAN, NAN);
    board.view->board_to_pixel(c, p);
    out.push_back(p);
  }
  return out;
}

PrintedShape printed_shape(const BoardSpec& spec) {
  // The shape's colour function reads the board: the shape keeps a copy of the spec alive.
  auto owned = std::make_shared<BoardSpec>(spec);
  PrintedShape shape = owned->improved  ? printed_shape(owned->improved_board)
                       : owned->charuco ? printed_shape(owned->charuco_board)
                                        : printed_shape(owned->plain_board);
  if (!shape.keep_alive) shape.keep_alive = owned;
  return shape;
}

BoardPhoto render_board_photo(const BoardSpec& spec, const model::Intrinsics& intrinsics, cv::Size size,
                              const BoardPose& pose, const RenderStyle& style) {
  const double square = spec.square_mm() > 0 ? spec.square_mm() : 25.0;  // a plain board's size may be unknown
  PrintedShape shape = printed_shape(spec);
  const cv::Rect2d paper = shape.paper;
  BoardPhoto photo;
  photo.distance_mm = pose.distance_mm;
  if (!(photo.distance_mm > 0)) {
    const double focal_px = std::min(intrinsics[model::ax], intrinsics[model::ay]);
    const double paper_mm = std::max(paper.width, paper.height) * square;
    photo.distance_mm = focal_px * paper_mm / (0.7 * std::min(size.width, size.height));
  }
  const Eigen::Matrix3d camera_from_board = model::rotation_xyz_deg(pose.rotation_deg);
  const Eigen::Vector3d centre_mm((paper.x + paper.width / 2) * square, (paper.y + paper.height / 2) * square, 0);
  const Eigen::Vector3d t =
      Eigen::Vector3d(pose.offset_mm.x, pose.offset_mm.y, photo.distance_mm) - camera_from_board * centre_mm;
  cv::Matx33d rotation;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) rotation(i, j) = camera_from_board(i, j);
  cv::Vec3d rvec;
  cv::Rodrigues(rotation, rvec);
  const bool has_origin = shape.has_origin;
  const cv::Point2d origin = shape.origin;
  SceneBoard board{std::move(shape),
                   std::make_shared<ModelCameraView>(intrinsics, rvec, cv::Vec3d(t.x(), t.y(), t.z()), square), true};
  photo.image = render_scene(size, {board}, style);
  photo.corners = true_corners(board);
  cv::Point2d o;
  if (has_origin && board.view->board_to_pixel(origin, o)) photo.origin = o;
  return photo;
}

}  // namespace goniocal::chessboard
