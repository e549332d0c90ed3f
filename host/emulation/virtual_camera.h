// The emulated rig's measuring camera: Aravis's own fake GigE Vision camera, served on loopback
// from inside the emulator, whose frames are rendered LED images. The host talks to it with its
// real Aravis backend in hardware-trigger mode (TriggerSource=Line0): the emulated board's
// trigger output releases exactly one frame per pulse, rendered from the table's TRUE angles at
// the trigger edge.
//
// How Line0 is wired: the fake camera waits for a trigger only while its TriggerSource register
// holds 1 and releases a frame when its TriggerSoftware register reads 1. Our GenICam XML maps
// Line0 onto that value 1 (the stock XML gives 1 to Software and 0 to a Line0 nothing fires), and
// the board's trigger writes the TriggerSoftware register. Software triggering is therefore not
// offered by this camera, as by many measuring cameras wired to a rig.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <thread>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <random>
#include <string>

#include "chessboard/render.h"
#include "vision/spot_render.h"

typedef struct _ArvGvFakeCamera ArvGvFakeCamera;
typedef struct _ArvFakeCamera ArvFakeCamera;
typedef struct _ArvBuffer ArvBuffer;

namespace goniocal::emulation {

// Where the LED's image falls for one trigger, in full-sensor pixels; nullopt: not in view.
struct SpotInView {
  double u = 0, v = 0;
};

// A chessboard in front of the camera for one trigger: its printed shape and how it maps onto
// the full sensor (the camera's true model at the table's true angles).
struct BoardInView {
  std::shared_ptr<const chessboard::PrintedShape> shape;
  std::shared_ptr<const chessboard::BoardView> view;
};

struct VirtualCameraOptions {
  std::string interface_address = "127.0.0.1";
  std::string serial = "goniocal-rig";  // at most 15 characters (GigE Vision bootstrap register)
  // The rendered scene around the spot (its size and position come from the frame and the ROI).
  double background_dn = 12.0;
  double read_noise_dn = 1.2;
  double electrons_per_dn = 8.0;
  double spot_sigma_px = 1.6;
  double flux_dn_per_us = 1.0;  // LED brightness: flux = this x exposure time
  double drop_ratio = 0.0;      // fault injection: triggers that produce no frame
  uint64_t seed = 7;
};

class VirtualCamera {
 public:
  VirtualCamera(const VirtualCameraOptions& options);
  ~VirtualCamera();
  VirtualCamera(const VirtualCamera&) = delete;
  VirtualCamera& operator=(const VirtualCamera&) = delete;

  // The Aravis device id the host opens ("aravis:<id>").
  std::string device_id() const;

  // The trigger input: called from the emulator's thread at every trigger edge with where the
  // spot is at that instant (nullopt: the LED is off or out of view). `scene_key` seeds the frame's
  // noise: the same for the same scene, so that a position measured again after a crash sees the
  // noise it saw before, and an interrupted run can be compared with an uninterrupted one.
  // Queues the image and releases one frame.
  void trigger(std::optional<SpotInView> spot, uint64_t scene_key);
  // The same for a board scene: the frame shows the board (exact area-sampled render, the
  // camera's noise), whatever the exposure.
  void trigger(const BoardInView& board, uint64_t scene_key);

  void set_drop_ratio(double ratio);
  void vanish();  // as if unplugged: the camera stops answering for good

  uint64_t triggers() const;
  uint64_t frames_rendered() const;
  uint64_t frames_dropped() const;
  uint64_t triggers_ignored() const;  // not acquiring, or busy with the previous trigger

 private:
  static void fill(ArvBuffer* buffer, void* self, uint32_t exposure_us, uint32_t gain, int pixel_format);
  ArvFakeCamera* fake() const;

  VirtualCameraOptions options_;
  int lock_fd_ = -1;  // flock on the address: one emulated camera per address at a time
  std::string genicam_path_;
  ArvGvFakeCamera* camera_ = nullptr;
  mutable std::mutex mutex_;
  struct PendingFrame {
    std::optional<SpotInView> spot;
    std::optional<BoardInView> board;
    uint64_t scene_key = 0;
    cv::Mat image;  // rendered ahead (board frames), or empty: rendered in fill()
  };
  void queue(PendingFrame frame);
  // A whole-sensor board frame takes a while to render; the fake camera's one thread also answers
  // GVCP, so rendering in fill() would stall the control channel (the host sees the camera
  // vanish). Board frames are rendered here, and released when ready.
  void render_ahead();
  std::thread render_thread_;
  std::condition_variable render_wake_;
  std::deque<PendingFrame> render_jobs_;  // guarded by mutex_
  bool stopping_ = false;                 // guarded by mutex_
  std::deque<PendingFrame> pending_;
  std::mt19937_64 rng_;
  uint64_t triggers_ = 0, rendered_ = 0, dropped_ = 0;
  uint64_t ignored_ = 0;  // triggers while not acquiring or still busy with the previous one
};

}  // namespace goniocal::emulation
