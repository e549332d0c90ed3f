#include "emulation/virtual_camera.h"

#include <arv.h>
#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "io/error.h"

namespace goniocal::emulation {
namespace {

// The stock fake camera's GenICam description with Line0 given the value that makes the fake
// camera wait for the TriggerSoftware register, and Software left out (nothing would fire it).
std::string rig_genicam_xml() {
  ArvFakeCamera* stock = arv_fake_camera_new("goniocal-xml");
  size_t size = 0;
  const char* xml = arv_fake_camera_get_genicam_xml(stock, &size);
  std::string text(xml, size);
  g_object_unref(stock);
  const std::string line0 = "<EnumEntry Name=\"Line0\" NameSpace=\"Standard\">\n\t\t\t<Value>0</Value>";
  const std::string software = "<EnumEntry Name=\"Software\" NameSpace=\"Standard\">\n\t\t\t<Value>1</Value>";
  const size_t a = text.find(line0), b = text.find(software);
  if (a == std::string::npos || b == std::string::npos) {
    throw Error(ErrorKind::internal, "this Aravis' fake camera XML has no TriggerSource Line0/Software entries to rewire");
  }
  // Software is left out: in this camera it could only be a value nothing triggers, and a
  // feature tree must offer only what works (Aravis's tools list and try every entry).
  const size_t software_end = text.find("</EnumEntry>", b);
  if (software_end == std::string::npos) {
    throw Error(ErrorKind::internal, "this Aravis' fake camera XML has an unterminated TriggerSource Software entry");
  }
  // Same length as the original, so `b` still points at the Software entry.
  text.replace(a, line0.size(), "<EnumEntry Name=\"Line0\" NameSpace=\"Standard\">\n\t\t\t<Value>1</Value>");
  size_t software_begin = b;
  while (software_begin > 0 && (text[software_begin - 1] == '\t' || text[software_begin - 1] == ' ')) --software_begin;
  size_t erase_end = software_end + std::string("</EnumEntry>").size();
  if (erase_end < text.size() && text[erase_end] == '\n') ++erase_end;
  text.erase(software_begin, erase_end - software_begin);
  return text;
}

uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Two independent standard normal numbers from one 64-bit key (Box-Muller).
std::pair<double, double> gaussian_pair(uint64_t key) {
  const uint64_t a = splitmix64(key), b = splitmix64(a);
  const double u1 = (static_cast<double>(a >> 11) + 0.5) * 0x1.0p-53;
  const double u2 = static_cast<double>(b >> 11) * 0x1.0p-53;
  const double r = std::sqrt(-2.0 * std::log(u1));
  return {r * std::cos(2 * M_PI * u2), r * std::sin(2 * M_PI * u2)};
}

// Shot and read noise from a hash of (scene, absolute pixel): the same scene gives the same
// noise whatever the ROI, and a sub-pixel change of the spot does not reshuffle it. `mean` is the
// noise-free image in output grey levels (CV_64F); `offset` is the ROI's place on the sensor.
cv::Mat with_sensor_noise(const cv::Mat& mean, cv::Point offset, const VirtualCameraOptions& options, bool sixteen,
                          uint64_t key) {
  const double scale = sixteen ? 256.0 : 1.0, full_scale = sixteen ? 65535.0 : 255.0;
  const double gain = options.electrons_per_dn / scale;
  const double read_noise = options.read_noise_dn * scale;
  cv::Mat image(mean.size(), sixteen ? CV_16U : CV_8U);
  for (int y = 0; y < mean.rows; ++y) {
    for (int x = 0; x < mean.cols; ++x) {
      const double m = mean.at<double>(y, x);
      const uint64_t pixel = (static_cast<uint64_t>(y + offset.y) << 32) | static_cast<uint64_t>(x + offset.x);
      const auto [z1, z2] = gaussian_pair(key ^ (pixel * 0xD1B54A32D192ED03ull));
      const double value = std::clamp(std::round(m + std::sqrt(std::max(m, 0.0) / gain) * z1 + read_noise * z2), 0.0, full_scale);
      if (sixteen) image.at<uint16_t>(y, x) = static_cast<uint16_t>(value);
      else image.at<uint8_t>(y, x) = static_cast<uint8_t>(value);
    }
  }
  return image;
}

// The board as the ROI sees it: the full-sensor view shifted by the ROI's offset.
class RoiView : public chessboard::BoardView {
 public:
  RoiView(std::shared_ptr<const chessboard::BoardView> sensor, cv::Point2d offset)
      : sensor_(std::move(sensor)), offset_(offset) {}
  bool board_to_pixel(cv::Point2d board, cv::Point2d& pixel) const override {
    if (!sensor_->board_to_pixel(board, pixel)) return false;
    pixel -= offset_;
    return true;
  }
  bool pixel_to_board(cv::Point2d pixel, cv::Point2d& board) const override {
    return sensor_->pixel_to_board(pixel + offset_, board);
  }

 private:
  std::shared_ptr<const chessboard::BoardView> sensor_;
  cv::Point2d offset_;
};

// The printed board, noise-free, in 8-bit grey levels (CV_64F): paper and ink lit evenly.
cv::Mat render_board(const BoardInView& board, cv::Rect roi) {
  chessboard::SceneBoard scene_board{*board.shape, std::make_shared<RoiView>(board.view, cv::Point2d(roi.x, roi.y))};
  chessboard::RenderStyle style;
  style.background = 60;
  style.black = 25;
  style.white = 200;
  style.supersampling = 4;
  return chessboard::render_scene_exact(roi.size(), {scene_board}, style);
}

// The network namespace this process lives in ("net4026531840"), "net" if it cannot be told.
std::string network_namespace_id() {
  struct stat st {};
  if (::stat("/proc/self/ns/net", &st) != 0) return "net";
  return "net" + std::to_string(static_cast<unsigned long long>(st.st_ino));
}

}  // namespace

VirtualCamera::VirtualCamera(const VirtualCameraOptions& options) : options_(options), rng_(options.seed) {
  if (options.serial.empty() || options.serial.size() > 15) {
    throw Error(ErrorKind::usage, "camera serial '" + options.serial + "' must have 1 to 15 characters");
  }
  // One fake camera per address and port in a network: a second one would bind only the broadcast
  // port and answer discovery while the first serves the control traffic. Emulators in one network
  // (a user's demo beside a test run) therefore take turns; the lock is per network namespace, so
  // tests that each run in a namespace of their own (tests/support/own_network) do not wait.
  const auto lock_path = std::filesystem::temp_directory_path() /
                         ("goniocal-gige-" + network_namespace_id() + "-" + options.interface_address + ".lock");
  lock_fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (lock_fd_ < 0) throw Error(ErrorKind::io, "cannot open the camera lock " + lock_path.string() + ": " + std::strerror(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    std::fprintf(stderr, "waiting for another emulated camera to release %s:3956 (lock %s)\n",
                 options.interface_address.c_str(), lock_path.c_str());
    if (::flock(lock_fd_, LOCK_EX) != 0) {
      ::close(lock_fd_);
      throw Error(ErrorKind::io, "cannot take the camera lock " + lock_path.string() + ": " + std::strerror(errno));
    }
  }
  genicam_path_ = (std::filesystem::temp_directory_path() /
                   ("goniocal-rig-camera-" + std::to_string(::getpid()) + ".xml"))
                      .string();
  std::ofstream(genicam_path_) << rig_genicam_xml();
  camera_ = arv_gv_fake_camera_new_full(options.interface_address.c_str(), options.serial.c_str(), genicam_path_.c_str());
  // The fake camera read its description while being made: the file goes now, so that no way of
  // ending the emulator (kill -9 included) leaves it in the temporary directory.
  std::error_code removed;
  std::filesystem::remove(genicam_path_, removed);
  if (!camera_ || !arv_gv_fake_camera_is_running(camera_) || !ARV_IS_FAKE_CAMERA(arv_gv_fake_camera_get_fake_camera(camera_))) {
    g_clear_object(&camera_);
    ::close(lock_fd_);
    throw Error(ErrorKind::device, "the emulated camera cannot serve GigE Vision on " + options.interface_address +
                                       " (is another fake camera bound to port 3956?)");
  }
  // The default 25 Hz limit would add up to 40 ms between a trigger and its frame.
  arv_fake_camera_set_trigger_frequency(fake(), 2000.0);
  // TriggerSource starts at a value the feature tree names (Line0), not at 0, which after the
  // rewiring names no entry (Aravis's tools read "(null)").
  arv_fake_camera_write_register(fake(), ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOURCE, 1);
  render_thread_ = std::thread([this] { render_ahead(); });
  arv_fake_camera_set_fill_pattern(
      fake(),
      [](ArvBuffer* buffer, void* self, guint32 exposure_us, guint32 gain, ArvPixelFormat format) {
        fill(buffer, self, exposure_us, gain, static_cast<int>(format));
      },
      this);
}

VirtualCamera::~VirtualCamera() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  render_wake_.notify_all();
  if (render_thread_.joinable()) render_thread_.join();
  vanish();
  ::close(lock_fd_);  // releases the address for the next emulator
}

ArvFakeCamera* VirtualCamera::fake() const { return arv_gv_fake_camera_get_fake_camera(camera_); }

std::string VirtualCamera::device_id() const { return "Aravis-Fake-" + options_.serial; }

void VirtualCamera::trigger(std::optional<SpotInView> spot, uint64_t scene_key) {
  queue({spot, std::nullopt, scene_key, {}});
}

void VirtualCamera::trigger(const BoardInView& board, uint64_t scene_key) { queue({std::nullopt, board, scene_key, {}}); }

void VirtualCamera::queue(PendingFrame frame) {
  std::unique_lock lock(mutex_);
  if (!camera_) return;
  ++triggers_;
  // As a real camera: a trigger while not acquiring, or while the previous one is still being
  // exposed and read out, makes no frame. Each frame then belongs to exactly one queued scene;
  // a scene queued for a trigger the camera never served would shift every later frame by one.
  guint32 acquiring = 0, busy = 0;
  arv_fake_camera_read_register(fake(), ARV_FAKE_CAMERA_REGISTER_ACQUISITION, &acquiring);
  arv_fake_camera_read_register(fake(), ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, &busy);
  if (!acquiring) {
    pending_.clear();
    render_jobs_.clear();
    arv_fake_camera_write_register(fake(), ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, 0);
    ++ignored_;
    return;
  }
  if (busy || !render_jobs_.empty()) {
    ++ignored_;
    return;
  }
  if (options_.drop_ratio > 0 && std::uniform_real_distribution<double>(0, 1)(rng_) < options_.drop_ratio) {
    ++dropped_;  // the trigger pulse was missed: no exposure, no frame
    return;
  }
  if (frame.board) {
    render_jobs_.push_back(std::move(frame));
    render_wake_.notify_one();
    return;
  }
  pending_.push_back(std::move(frame));
  arv_fake_camera_write_register(fake(), ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, 1);
}

void VirtualCamera::render_ahead() {
  std::unique_lock lock(mutex_);
  for (;;) {
    render_wake_.wait(lock, [&] { return stopping_ || !render_jobs_.empty(); });
    if (stopping_) return;
    PendingFrame job = std::move(render_jobs_.front());
    render_jobs_.pop_front();
    if (!camera_) continue;
    guint32 x0 = 0, y0 = 0, width = 0, height = 0, format = 0;
    arv_fake_camera_read_register(fake(), ARV_FAKE_CAMERA_REGISTER_X_OFFSET, &x0);
    arv_fake_camera_read_register(fake(), ARV_FAKE_CAMERA_REGISTER_Y_OFFSET, &y0);
    arv_fake_camera_read_register(fake(), ARV_FAKE_CAMERA_REGISTER_WIDTH, &width);
    arv_fake_camera_read_register(fake(), ARV_FAKE_CAMERA_REGISTER_HEIGHT, &height);
    arv_fake_camera_read_register(fake(), ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT, &format);
    const bool sixteen = format == ARV_PIXEL_FORMAT_MONO_16;
    const cv::Rect roi(static_cast<int>(x0), static_cast<int>(y0), static_cast<int>(width), static_cast<int>(height));
    const VirtualCameraOptions options = options_;
    lock.unlock();
    job.image = with_sensor_noise(render_board(*job.board, roi) * (sixteen ? 256.0 : 1.0), roi.tl(), options, sixteen,
                                  options.seed * 0x9E3779B97F4A7C15ull ^ job.scene_key);
    lock.lock();
    if (!camera_) continue;
    pending_.push_back(std::move(job));
    arv_fake_camera_write_register(fake(), ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE, 1);
  }
}

void VirtualCamera::set_drop_ratio(double ratio) {
  std::lock_guard lock(mutex_);
  options_.drop_ratio = ratio;
}

void VirtualCamera::vanish() {
  std::lock_guard lock(mutex_);
  g_clear_object(&camera_);
}

uint64_t VirtualCamera::triggers() const {
  std::lock_guard lock(mutex_);
  return triggers_;
}
uint64_t VirtualCamera::frames_rendered() const {
  std::lock_guard lock(mutex_);
  return rendered_;
}
uint64_t VirtualCamera::triggers_ignored() const {
  std::lock_guard lock(mutex_);
  return ignored_;
}
uint64_t VirtualCamera::frames_dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

void VirtualCamera::fill(ArvBuffer* buffer, void* user, uint32_t exposure_us, uint32_t, int pixel_format) {
  auto* self = static_cast<VirtualCamera*>(user);
  PendingFrame pending;
  {
    std::lock_guard lock(self->mutex_);
    if (!self->pending_.empty()) {
      pending = self->pending_.front();
      self->pending_.pop_front();
    }
    ++self->rendered_;
  }
  const std::optional<SpotInView>& spot = pending.spot;
  guint32 x0 = 0, y0 = 0;
  arv_fake_camera_read_register(self->fake(), ARV_FAKE_CAMERA_REGISTER_X_OFFSET, &x0);
  arv_fake_camera_read_register(self->fake(), ARV_FAKE_CAMERA_REGISTER_Y_OFFSET, &y0);
  const int width = arv_buffer_get_image_width(buffer), height = arv_buffer_get_image_height(buffer);
  const bool sixteen = pixel_format == ARV_PIXEL_FORMAT_MONO_16;
  const cv::Rect roi(static_cast<int>(x0), static_cast<int>(y0), width, height);
  const double scale = sixteen ? 256.0 : 1.0;
  cv::Mat image = pending.image;
  if (image.empty() || image.cols != width || image.rows != height || (image.depth() == CV_16U) != sixteen) {
    cv::Mat expected;  // noise-free, in output grey levels
    if (pending.board) {
      expected = render_board(*pending.board, roi) * scale;
    } else {
      vision::SpotScene scene;
      scene.width = width;
      scene.height = height;
      scene.background = self->options_.background_dn * scale;
      if (spot) {
        vision::RenderedSpot s;
        s.u = spot->u - x0;
        s.v = spot->v - y0;
        s.size = self->options_.spot_sigma_px;
        s.flux = self->options_.flux_dn_per_us * exposure_us * scale;
        scene.spots.push_back(s);
      }
      expected = vision::render_expected(scene);
    }
    image = with_sensor_noise(expected, roi.tl(), self->options_, sixteen,
                              self->options_.seed * 0x9E3779B97F4A7C15ull ^ pending.scene_key);
  }
  // The buffer reports no size while being filled; the fake camera sized it for this payload.
  auto* data = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
  const size_t row = static_cast<size_t>(width) * (sixteen ? 2 : 1);
  for (int y = 0; y < height; ++y) std::memcpy(data + row * static_cast<size_t>(y), image.ptr(y), row);
}

}  // namespace goniocal::emulation
