#include "camera/aravis_camera.h"

#include <arv.h>

#include <atomic>
#include <cmath>
#include <mutex>

#include "camera/frame_id.h"
#include "io/error.h"

namespace goniocal::camera {
namespace {

// PFNC codes Aravis 0.8 has no macro for.
constexpr ArvPixelFormat pfnc_mono10p = 0x010A0046u;
constexpr ArvPixelFormat pfnc_mono12p = 0x010C0047u;

std::optional<PixelFormat> from_arv_pixel_format(ArvPixelFormat format) {
  switch (format) {
    case ARV_PIXEL_FORMAT_MONO_8: return PixelFormat::mono8;
    case ARV_PIXEL_FORMAT_MONO_10: return PixelFormat::mono10;
    case ARV_PIXEL_FORMAT_MONO_12: return PixelFormat::mono12;
    case ARV_PIXEL_FORMAT_MONO_16: return PixelFormat::mono16;
    case ARV_PIXEL_FORMAT_MONO_10_PACKED: return PixelFormat::mono10_packed;
    case ARV_PIXEL_FORMAT_MONO_12_PACKED: return PixelFormat::mono12_packed;
    case pfnc_mono10p: return PixelFormat::mono10p;
    case pfnc_mono12p: return PixelFormat::mono12p;
    default: return std::nullopt;
  }
}

// Takes ownership of a GError and throws it as our error, naming the camera and the step.
// A camera that does not answer is a device problem whatever the step (a refused value is the
// caller's kind): the run loop retries and reopens on device errors, never on bad input.
void check(GError* error, ErrorKind kind, const std::string& what) {
  if (!error) return;
  if (error->domain == ARV_DEVICE_ERROR &&
      (error->code == ARV_DEVICE_ERROR_TIMEOUT || error->code == ARV_DEVICE_ERROR_NOT_CONNECTED ||
       error->code == ARV_DEVICE_ERROR_TRANSFER_ERROR || error->code == ARV_DEVICE_ERROR_PROTOCOL_ERROR)) {
    kind = ErrorKind::device;
  }
  const std::string message = what + ": " + error->message;
  g_error_free(error);
  throw Error(kind, message);
}

std::string or_empty(const char* s) { return s ? s : ""; }

class AravisCamera final : public Camera {
 public:
  AravisCamera(ArvCamera* camera, CameraInfo info) : camera_(camera), info_(std::move(info)) {
    control_lost_handler_ = g_signal_connect(arv_camera_get_device(camera_), "control-lost",
                                             G_CALLBACK(&AravisCamera::on_control_lost), this);
    if (arv_camera_is_gv_device(camera_)) {
      // On loopback and on hosts without CAP_NET_RAW the packet socket delivers nothing.
      arv_camera_gv_set_stream_options(camera_, ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
    }
  }

  ~AravisCamera() override {
    try {
      stop();
    } catch (...) {  // a vanished camera cannot be stopped; the objects are still freed below
    }
    if (!control_lost_) restore();
    g_signal_handler_disconnect(arv_camera_get_device(camera_), control_lost_handler_);
    g_clear_object(&camera_);
  }

  CameraInfo info() const override { return info_; }

  void configure(const CameraConfig& config) override {
    if (stream_) throw Error(ErrorKind::internal, name() + ": configure() while streaming");
    save_settings();
    GError* error = nullptr;
    if (config.pixel_format) {
      arv_camera_set_pixel_format_from_string(camera_, to_string(*config.pixel_format).c_str(), &error);
      check(error, ErrorKind::bad_input, name() + ": PixelFormat " + to_string(*config.pixel_format));
    }
    if (config.roi) {
      const cv::Rect& r = *config.roi;
      arv_camera_set_region(camera_, r.x, r.y, r.width, r.height, &error);
      check(error, ErrorKind::bad_input, name() + ": region " + std::to_string(r.width) + "x" + std::to_string(r.height));
    }
    if (config.exposure_us) set_exposure(*config.exposure_us);
    if (config.gain_db) {
      arv_camera_set_gain(camera_, *config.gain_db, &error);
      check(error, ErrorKind::bad_input, name() + ": Gain");
    }
    configure_trigger(config.trigger);
    buffer_count_ = std::max(2, config.buffer_count);
  }

  void start() override {
    if (stream_) return;
    GError* error = nullptr;
    arv_camera_set_acquisition_mode(camera_, ARV_ACQUISITION_MODE_CONTINUOUS, &error);
    check(error, ErrorKind::device, name() + ": AcquisitionMode");
    stream_ = arv_camera_create_stream(camera_, nullptr, nullptr, &error);
    check(error, ErrorKind::device, name() + ": creating the stream");
    if (ARV_IS_GV_STREAM(stream_)) {
      g_object_set(stream_, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_AUTO, "packet-resend",
                   ARV_GV_STREAM_PACKET_RESEND_ALWAYS, nullptr);
    }
    const guint payload = arv_camera_get_payload(camera_, &error);
    check(error, ErrorKind::device, name() + ": PayloadSize");
    for (int i = 0; i < buffer_count_; ++i) arv_stream_push_buffer(stream_, arv_buffer_new(payload, nullptr));
    arv_camera_start_acquisition(camera_, &error);
    check(error, ErrorKind::device, name() + ": AcquisitionStart");
  }

  void stop() override {
    if (!stream_) return;
    GError* error = nullptr;
    if (!control_lost_) arv_camera_stop_acquisition(camera_, &error);
    accumulate_stream_statistics();
    g_clear_object(&stream_);
    if (error) g_error_free(error);  // stopping a camera that is going away is not an error
  }

  std::optional<Frame> next_frame(std::chrono::milliseconds timeout) override {
    if (!stream_) throw Error(ErrorKind::internal, name() + ": next_frame() before start()");
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    for (;;) {
      if (control_lost_) throw vanished("the control channel was lost");
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - std::chrono::steady_clock::now());
      // A zero timeout polls (draining stale frames): an empty queue is then no timeout.
      const bool poll = timeout.count() <= 0;
      ArvBuffer* buffer = poll ? arv_stream_try_pop_buffer(stream_)
                          : left.count() > 0 ? arv_stream_timeout_pop_buffer(stream_, guint64(left.count())) : nullptr;
      if (!buffer) {
        if (poll) return std::nullopt;
        {
          std::lock_guard lock(stats_mutex_);
          ++stats_.timeouts;
        }
        probe_control_channel();
        return std::nullopt;
      }
      std::optional<Frame> frame = decode(buffer);
      arv_stream_push_buffer(stream_, buffer);
      if (frame) return frame;  // incomplete frames are counted and the wait goes on
    }
  }

  void software_trigger() override {
    GError* error = nullptr;
    arv_camera_software_trigger(camera_, &error);
    if (error && error->domain == ARV_DEVICE_ERROR && error->code == ARV_DEVICE_ERROR_TIMEOUT) {
      const std::string why = std::string("no answer to TriggerSoftware: ") + error->message;
      g_error_free(error);
      throw vanished(why);
    }
    check(error, ErrorKind::device, name() + ": TriggerSoftware");
  }

  void set_exposure(double exposure_us) override {
    GError* error = nullptr;
    arv_camera_set_exposure_time(camera_, exposure_us, &error);
    check(error, ErrorKind::bad_input, name() + ": ExposureTime " + std::to_string(exposure_us) + " us");
  }

  bool move_roi(cv::Point origin) override {
    GError* error = nullptr;
    arv_camera_set_integer(camera_, "OffsetX", origin.x, &error);
    if (!error) arv_camera_set_integer(camera_, "OffsetY", origin.y, &error);
    if (!error) return true;
    g_error_free(error);  // locked while acquiring on this camera: the caller restarts the stream
    return false;
  }

  StreamStats stats() const override {
    std::lock_guard lock(stats_mutex_);
    StreamStats s = stats_;
    s.lost_frame_ids = ids_.lost();
    if (stream_) {
      guint64 completed = 0, failures = 0, underruns = 0;
      arv_stream_get_statistics(stream_, &completed, &failures, &underruns);
      s.underruns += underruns;
      if (ARV_IS_GV_STREAM(stream_)) {
        guint64 resent = 0, missing = 0;
        arv_gv_stream_get_statistics(ARV_GV_STREAM(stream_), &resent, &missing);
        s.resent_packets += resent;
        s.missing_packets += missing;
      }
    }
    return s;
  }

 private:
  std::string name() const { return "camera " + info_.id; }

  // Marks the camera gone (stop() then skips the control writes that could only time out).
  Error vanished(const std::string& why) {
    control_lost_ = true;
    return Error(ErrorKind::device, name() + " vanished mid-stream: " + why);
  }

  static void on_control_lost(ArvDevice*, gpointer self) {
    static_cast<AravisCamera*>(self)->control_lost_ = true;
  }

  // A silent stream is normal in trigger mode; a camera that no longer answers a register read
  // (the bootstrap register at address 0, present in GigE Vision and USB3 Vision) is gone.
  void probe_control_channel() {
    GError* error = nullptr;
    guint32 value = 0;
    if (!arv_device_read_register(arv_camera_get_device(camera_), 0, &value, &error)) {
      const std::string why = error ? error->message : "no answer to a register read";
      if (error) g_error_free(error);
      throw vanished(why);
    }
  }

  // What configure() and move_roi() change, as the camera had it before: put back when the camera
  // is closed, so a run leaves the camera as it found it (free-running, full frame).
  struct Saved {
    std::string pixel_format;
    gint x = 0, y = 0, width = 0, height = 0;
    bool has_region = false;
    std::optional<double> exposure_us, gain_db;
    std::string trigger_mode, trigger_source, trigger_activation;
  };

  std::string feature_string(const char* feature) {
    GError* error = nullptr;
    if (!arv_camera_is_feature_available(camera_, feature, &error) || error) {
      if (error) g_error_free(error);
      return {};
    }
    const char* value = arv_camera_get_string(camera_, feature, &error);
    if (error) {
      g_error_free(error);
      return {};
    }
    return or_empty(value);
  }

  void save_settings() {
    if (saved_) return;
    Saved s;
    GError* error = nullptr;
    const char* format = arv_camera_get_pixel_format_as_string(camera_, &error);
    if (!error) s.pixel_format = or_empty(format);
    g_clear_error(&error);
    arv_camera_get_region(camera_, &s.x, &s.y, &s.width, &s.height, &error);
    s.has_region = !error;
    g_clear_error(&error);
    const double exposure = arv_camera_get_exposure_time(camera_, &error);
    if (!error) s.exposure_us = exposure;
    g_clear_error(&error);
    const double gain = arv_camera_get_gain(camera_, &error);
    if (!error) s.gain_db = gain;
    g_clear_error(&error);
    if (arv_camera_is_feature_available(camera_, "TriggerSelector", &error) && !error) {
      arv_camera_set_string(camera_, "TriggerSelector", "FrameStart", &error);
      g_clear_error(&error);
      s.trigger_mode = feature_string("TriggerMode");
      s.trigger_source = feature_string("TriggerSource");
      s.trigger_activation = feature_string("TriggerActivation");
    }
    g_clear_error(&error);
    saved_ = s;
  }

  // Best effort: a camera that refuses a value now keeps what the run set. A camera that does
  // not answer (gone, or being reopened after a fault) is left alone at once: each write to it
  // would wait for its timeout.
  void restore() {
    if (!saved_) return;
    const Saved s = *saved_;
    saved_.reset();
    GError* error = nullptr;
    guint32 bootstrap = 0;
    if (!arv_device_read_register(arv_camera_get_device(camera_), 0, &bootstrap, &error)) {
      g_clear_error(&error);
      return;
    }
    bool answering = true;
    auto gone = [&] {
      if (error && error->domain == ARV_DEVICE_ERROR &&
          (error->code == ARV_DEVICE_ERROR_TIMEOUT || error->code == ARV_DEVICE_ERROR_NOT_CONNECTED))
        answering = false;
      g_clear_error(&error);
      return !answering;
    };
    auto put = [&](const char* feature, const std::string& value) {
      if (value.empty() || !answering) return;
      arv_camera_set_string(camera_, feature, value.c_str(), &error);
      gone();
    };
    put("TriggerSelector", "FrameStart");
    put("TriggerMode", s.trigger_mode);
    put("TriggerSource", s.trigger_source);
    put("TriggerActivation", s.trigger_activation);
    if (answering && !s.pixel_format.empty()) {
      arv_camera_set_pixel_format_from_string(camera_, s.pixel_format.c_str(), &error);
      gone();
    }
    if (answering && s.has_region) {
      arv_camera_set_region(camera_, s.x, s.y, s.width, s.height, &error);
      gone();
    }
    if (answering && s.exposure_us) {
      arv_camera_set_exposure_time(camera_, *s.exposure_us, &error);
      gone();
    }
    if (answering && s.gain_db) {
      arv_camera_set_gain(camera_, *s.gain_db, &error);
      gone();
    }
  }

  void set_feature(const char* feature, const std::string& value) {
    GError* error = nullptr;
    arv_camera_set_string(camera_, feature, value.c_str(), &error);
    check(error, ErrorKind::bad_input, name() + ": " + feature + "=" + value);
  }

  void configure_trigger(const TriggerConfig& trigger) {
    GError* error = nullptr;
    const bool has_trigger = arv_camera_is_feature_available(camera_, "TriggerMode", &error);
    check(error, ErrorKind::device, name() + ": TriggerMode");
    if (!has_trigger) {
      if (trigger.mode != TriggerMode::free_run)
        throw Error(ErrorKind::bad_input, name() + " has no TriggerMode feature: only free-running is possible");
      return;
    }
    set_feature("TriggerSelector", "FrameStart");
    if (trigger.mode == TriggerMode::free_run) {
      set_feature("TriggerMode", "Off");
      return;
    }
    set_feature("TriggerSource", trigger.mode == TriggerMode::software ? "Software" : "Line" + std::to_string(trigger.line));
    if (trigger.mode == TriggerMode::hardware) {
      const bool has_activation = arv_camera_is_feature_available(camera_, "TriggerActivation", &error);
      check(error, ErrorKind::device, name() + ": TriggerActivation");
      const bool rising = trigger.activation == TriggerActivation::rising_edge;
      if (has_activation) set_feature("TriggerActivation", rising ? "RisingEdge" : "FallingEdge");
      else if (!rising)
        throw Error(ErrorKind::bad_input, name() + " has no TriggerActivation feature: only its default edge");
    }
    set_feature("TriggerMode", "On");
  }

  std::optional<Frame> decode(ArvBuffer* buffer) {
    std::lock_guard lock(stats_mutex_);
    if (arv_buffer_get_status(buffer) != ARV_BUFFER_STATUS_SUCCESS) {
      ++stats_.failed_frames;  // missing packets or a timeout inside the frame: counted, not fatal
      return std::nullopt;
    }
    const auto format = from_arv_pixel_format(arv_buffer_get_image_pixel_format(buffer));
    if (!format) {
      ++stats_.failed_frames;
      return std::nullopt;
    }
    size_t size = 0;
    const auto* data = static_cast<const std::uint8_t*>(arv_buffer_get_image_data(buffer, &size));
    Frame frame;
    try {
      frame.image = unpack_pixels(*format, {data, size}, arv_buffer_get_image_width(buffer),
                                  arv_buffer_get_image_height(buffer));
    } catch (const Error&) {
      ++stats_.failed_frames;  // a payload shorter than its header says
      return std::nullopt;
    }
    frame.bits = significant_bits(*format);
    frame.frame_id = ids_.unwrap(arv_buffer_get_frame_id(buffer));
    frame.camera_timestamp_ns = arv_buffer_get_timestamp(buffer);
    const guint64 received = arv_buffer_get_system_timestamp(buffer);
    frame.host_timestamp_ns = received ? std::int64_t(received) : host_time_ns();
    ++stats_.frames;
    return frame;
  }

  void accumulate_stream_statistics() {
    const StreamStats now = stats();
    std::lock_guard lock(stats_mutex_);
    stats_.underruns = now.underruns;
    stats_.resent_packets = now.resent_packets;
    stats_.missing_packets = now.missing_packets;
  }

  ArvCamera* camera_;
  ArvStream* stream_ = nullptr;
  CameraInfo info_;
  gulong control_lost_handler_ = 0;
  std::atomic<bool> control_lost_{false};
  int buffer_count_ = 16;
  std::optional<Saved> saved_;
  mutable std::mutex stats_mutex_;
  StreamStats stats_;
  FrameIdUnwrapper ids_{16, true};  // GigE Vision 1.x block ids: 16 bits, 0 reserved
};

CameraInfo device_info(unsigned index) {
  CameraInfo info;
  info.backend = "aravis";
  info.id = or_empty(arv_get_device_id(index));
  info.vendor = or_empty(arv_get_device_vendor(index));
  info.model = or_empty(arv_get_device_model(index));
  info.serial = or_empty(arv_get_device_serial_nbr(index));
  info.address = or_empty(arv_get_device_address(index));
  info.protocol = or_empty(arv_get_device_protocol(index));
  info.hardware_trigger = true;
  return info;
}

}  // namespace

std::vector<CameraInfo> list_aravis_cameras() {
  arv_update_device_list();
  std::vector<CameraInfo> cameras;
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) cameras.push_back(device_info(i));
  return cameras;
}

std::unique_ptr<Camera> open_aravis_camera(const std::string& name) {
  arv_update_device_list();
  std::string seen;
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    const CameraInfo info = device_info(i);
    const std::string physical = or_empty(arv_get_device_physical_id(i));
    seen += (seen.empty() ? "" : ", ") + info.id;
    if (name != info.id && name != info.serial && name != info.address && name != physical) continue;
    GError* error = nullptr;
    ArvCamera* camera = arv_camera_new(info.id.c_str(), &error);
    check(error, ErrorKind::device, "camera " + name + " (" + info.id + ") will not open");
    return std::make_unique<AravisCamera>(camera, info);
  }
  throw Error(ErrorKind::device, "no Aravis camera matches '" + name + "' (found: " + (seen.empty() ? "none" : seen) + ")");
}

}  // namespace goniocal::camera
