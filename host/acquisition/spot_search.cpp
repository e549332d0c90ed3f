// SpotPredictor and the tile search: see spot_search.h.
#include "acquisition/spot_search.h"

#include <algorithm>
#include <cmath>

namespace goniocal::acquisition {
namespace {

constexpr double kDegToRad = M_PI / 180.0;

}  // namespace

SpotPredictor::SpotPredictor(const Plan& plan)
    : nominal_(model::nominal_intrinsics(plan.image_width, plan.image_height, plan.pixel_pitch_um, plan.focal_mm)) {}

void SpotPredictor::learn(double psi_deg, double phi_deg, double u, double v) {
  Eigen::Vector3d ray;
  if (model::unproject(nominal_, u, v, &ray)) {
    ray_ = model::table_rotation(psi_deg * kDegToRad, phi_deg * kDegToRad).transpose() * ray;
  }
  correction_ = Eigen::Vector2d::Zero();
}

std::optional<Eigen::Vector2d> SpotPredictor::nominal(double psi_deg, double phi_deg) const {
  if (!ray_) return std::nullopt;
  const Eigen::Vector3d p = model::table_rotation(psi_deg * kDegToRad, phi_deg * kDegToRad) * *ray_;
  double uv[2];
  if (!model::project(nominal_.data(), p.data(), uv)) return std::nullopt;
  return Eigen::Vector2d(uv[0], uv[1]);
}

std::optional<Eigen::Vector2d> SpotPredictor::predict(double psi_deg, double phi_deg) const {
  auto n = nominal(psi_deg, phi_deg);
  if (!n) return std::nullopt;
  return *n + correction_;
}

void SpotPredictor::observed(double psi_deg, double phi_deg, double u, double v) {
  if (auto n = nominal(psi_deg, phi_deg)) correction_ = Eigen::Vector2d(u, v) - *n;
}

std::vector<TileCentre> search_tiles(int width, int height, int tile) {
  std::vector<TileCentre> centres;
  for (int y = tile / 2; y - tile / 2 < height; y += tile) {
    for (int x = tile / 2; x - tile / 2 < width; x += tile) centres.push_back({static_cast<double>(x), static_cast<double>(y)});
  }
  const double mx = width / 2.0, my = height / 2.0;
  auto distance = [&](const TileCentre& c) { return std::sqrt((c.x - mx) * (c.x - mx) + (c.y - my) * (c.y - my)); };
  std::sort(centres.begin(), centres.end(),
            [&](const TileCentre& a, const TileCentre& b) { return distance(a) < distance(b); });
  return centres;
}

}  // namespace goniocal::acquisition
