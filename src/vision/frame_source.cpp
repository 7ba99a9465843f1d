// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/vision/frame_source.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <thread>

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "morepucks/log/logging.hpp"
#include "morepucks/model/error.hpp"

namespace morepucks::vision {

namespace {
void toBgr(cv::Mat& image) {
  if (image.type() == CV_8UC3) return;
  if (image.type() == CV_8UC1) {
    cv::cvtColor(image, image, cv::COLOR_GRAY2BGR);
  } else if (image.type() == CV_8UC4) {
    cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  } else {
    throw IoError(fmt::format("unsupported frame type {}", image.type()));
  }
}
}  // namespace

// ---- CameraSource ------------------------------------------------------------------------------

struct CameraSource::Impl {
  cv::VideoCapture cap;
  std::chrono::steady_clock::time_point opened;
  std::uint64_t index = 0;
  SourceInfo info;
  std::string device;
  mutable std::mutex m;
  CameraReport report;                         ///< guarded by m
  std::optional<CameraImageSettings> pending;  ///< guarded by m; applied by read()

  // Applies the image settings (capture thread, or the constructor) and records what was refused.
  void applyImage(const CameraImageSettings& s, std::vector<std::string>& warnings) {
    auto set = [&](int prop, double value, const char* name) {
      if (!cap.set(prop, value)) warnings.push_back(fmt::format("camera refused {} = {}", name, value));
    };
    // V4L2 auto exposure: 1 = manual, 3 = aperture priority (OpenCV passes the value through).
    if (s.auto_exposure) set(cv::CAP_PROP_AUTO_EXPOSURE, *s.auto_exposure ? 3.0 : 1.0, "auto_exposure");
    if (s.exposure) set(cv::CAP_PROP_EXPOSURE, *s.exposure, "exposure");
    if (s.gain) set(cv::CAP_PROP_GAIN, *s.gain, "gain");
    if (s.auto_white_balance) set(cv::CAP_PROP_AUTO_WB, *s.auto_white_balance ? 1.0 : 0.0, "auto_white_balance");
    if (s.white_balance_k) set(cv::CAP_PROP_WB_TEMPERATURE, *s.white_balance_k, "white_balance_k");
  }

  // Reads back what the driver actually uses.
  CameraReport readBack(std::vector<std::string> warnings) {
    CameraReport r;
    r.width_px = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_WIDTH));
    r.height_px = static_cast<int>(cap.get(cv::CAP_PROP_FRAME_HEIGHT));
    r.fps = cap.get(cv::CAP_PROP_FPS);
    r.auto_exposure = cap.get(cv::CAP_PROP_AUTO_EXPOSURE);
    r.exposure = cap.get(cv::CAP_PROP_EXPOSURE);
    r.gain = cap.get(cv::CAP_PROP_GAIN);
    r.auto_white_balance = cap.get(cv::CAP_PROP_AUTO_WB);
    r.white_balance_k = cap.get(cv::CAP_PROP_WB_TEMPERATURE);
    r.backend = cap.getBackendName();
    r.warnings = std::move(warnings);
    if (r.auto_white_balance > 0.5) {
      r.warnings.push_back("auto white balance is on: marker colours (robot identities) may drift");
    }
    return r;
  }

  void log(const CameraReport& r) const {
    for (const auto& w : r.warnings) log::logger()->warn("camera {}: {}", device, w);
    log::logger()->info("camera {} ({}): {}x{} @ {} fps, auto_exposure {}, exposure {}, gain {}, auto_wb {}, wb {} K",
                        device, r.backend, r.width_px, r.height_px, r.fps, r.auto_exposure, r.exposure, r.gain,
                        r.auto_white_balance, r.white_balance_k);
  }
};

CameraImageSettings imageSettingsOf(const CameraSettings& s) {
  CameraImageSettings image;
  image.auto_exposure = s.auto_exposure;
  image.exposure = s.exposure;
  image.gain = s.gain;
  image.auto_white_balance = s.auto_white_balance;
  image.white_balance_k = s.white_balance_k;
  return image;
}

CameraSource::CameraSource(const CameraSettings& s) : impl_(std::make_unique<Impl>()) {
  const bool numeric = !s.device.empty() && std::all_of(s.device.begin(), s.device.end(), [](char c) {
    return std::isdigit(static_cast<unsigned char>(c)) != 0;
  });
  const bool ok =
      numeric ? impl_->cap.open(std::stoi(s.device), cv::CAP_V4L2) : impl_->cap.open(s.device, cv::CAP_V4L2);
  if (!ok || !impl_->cap.isOpened()) {
    throw IoError(fmt::format("cannot open camera \"{}\" (V4L2)", s.device));
  }
  impl_->device = s.device;
  auto& cap = impl_->cap;
  std::vector<std::string> warnings;
  auto set = [&](int prop, double value, const char* name) {
    if (!cap.set(prop, value)) warnings.push_back(fmt::format("camera refused {} = {}", name, value));
  };
  if (s.fourcc.size() == 4) {
    set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc(s.fourcc[0], s.fourcc[1], s.fourcc[2], s.fourcc[3]), "fourcc");
  }
  set(cv::CAP_PROP_FRAME_WIDTH, s.width_px, "width");
  set(cv::CAP_PROP_FRAME_HEIGHT, s.height_px, "height");
  set(cv::CAP_PROP_FPS, s.fps, "fps");
  impl_->applyImage(imageSettingsOf(s), warnings);
  CameraReport r = impl_->readBack(std::move(warnings));
  if (r.width_px != s.width_px || r.height_px != s.height_px) {
    r.warnings.push_back(
        fmt::format("camera delivers {}x{} instead of {}x{}", r.width_px, r.height_px, s.width_px, s.height_px));
  }
  impl_->log(r);
  impl_->info = SourceInfo{fmt::format("camera {}", s.device), r.width_px, r.height_px, r.fps, -1};
  impl_->report = std::move(r);
  impl_->opened = std::chrono::steady_clock::now();
}

CameraSource::~CameraSource() = default;

CameraReport CameraSource::report() const {
  std::lock_guard<std::mutex> lock(impl_->m);
  return impl_->report;
}

void CameraSource::requestImageSettings(const CameraImageSettings& settings) {
  std::lock_guard<std::mutex> lock(impl_->m);
  impl_->pending = settings;
}

bool CameraSource::read(Frame& frame) {
  std::optional<CameraImageSettings> pending;
  {
    std::lock_guard<std::mutex> lock(impl_->m);
    pending.swap(impl_->pending);
  }
  if (pending) {  // between two frames, on the capture thread: the only thread touching the device
    std::vector<std::string> warnings;
    impl_->applyImage(*pending, warnings);
    CameraReport r = impl_->readBack(std::move(warnings));
    impl_->log(r);
    std::lock_guard<std::mutex> lock(impl_->m);
    impl_->report = std::move(r);
  }
  if (!impl_->cap.grab()) throw IoError("camera stopped delivering frames");
  const auto now = std::chrono::steady_clock::now();
  if (!impl_->cap.retrieve(frame.image) || frame.image.empty()) throw IoError("camera frame could not be decoded");
  toBgr(frame.image);
  frame.stamp = std::chrono::duration_cast<Timestamp>(now - impl_->opened);
  frame.index = impl_->index++;
  return true;
}

SourceInfo CameraSource::info() const {
  return impl_->info;
}

// ---- VideoFileSource ---------------------------------------------------------------------------

struct VideoFileSource::Impl {
  cv::VideoCapture cap;
  std::chrono::steady_clock::time_point start;
  cv::Mat first;  ///< decoded at open to validate the file
};

VideoFileSource::VideoFileSource(const std::string& path, Pacing pacing)
    : impl_(std::make_unique<Impl>()), path_(path), pacing_(pacing) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw IoError(fmt::format("video file \"{}\" does not exist", path));
  if (!impl_->cap.open(path, cv::CAP_FFMPEG) || !impl_->cap.isOpened()) {
    throw IoError(fmt::format("cannot decode video \"{}\" (not a video, or corrupt)", path));
  }
  if (!impl_->cap.read(impl_->first) || impl_->first.empty()) {
    throw IoError(fmt::format("video \"{}\" contains no decodable frame", path));
  }
  toBgr(impl_->first);
  info_.description = path;
  info_.width_px = impl_->first.cols;
  info_.height_px = impl_->first.rows;
  info_.fps = impl_->cap.get(cv::CAP_PROP_FPS);
  if (!(info_.fps > 0.0 && info_.fps < 10000.0)) info_.fps = 30.0;
  const double count = impl_->cap.get(cv::CAP_PROP_FRAME_COUNT);
  info_.frame_count = count > 0 ? static_cast<std::int64_t>(std::llround(count)) : -1;
}

VideoFileSource::~VideoFileSource() = default;

bool VideoFileSource::read(Frame& frame) {
  if (ended_) return false;
  if (next_index_ == 0) {
    frame.image = impl_->first;
    impl_->first = cv::Mat();
    impl_->start = std::chrono::steady_clock::now();
  } else if (!impl_->cap.read(frame.image) || frame.image.empty()) {
    ended_ = true;
    return false;
  }
  toBgr(frame.image);
  frame.index = next_index_++;
  frame.stamp = fromSeconds(static_cast<double>(frame.index) / info_.fps);
  if (pacing_ == Pacing::real_time) std::this_thread::sleep_until(impl_->start + frame.stamp);
  return true;
}

SourceInfo VideoFileSource::info() const {
  return info_;
}

bool VideoFileSource::truncated() const {
  return ended_ && info_.frame_count > 0 && static_cast<std::int64_t>(next_index_) + 1 < info_.frame_count;
}

std::string VideoFileSource::endProblem() const {
  if (!truncated()) {
    return {};
  }
  return fmt::format("video \"{}\" is truncated: {} of {} frames could be decoded", path_, next_index_,
                     info_.frame_count);
}

// ---- GeneratedSource ---------------------------------------------------------------------------

GeneratedSource::GeneratedSource(Generator generator, double fps, std::int64_t frame_count, Pacing pacing,
                                 SourceInfo info)
    : generator_(std::move(generator)),
      fps_(fps),
      frame_count_(frame_count),
      pacing_(pacing),
      info_(std::move(info)),
      start_(std::chrono::steady_clock::now()) {
  MOREPUCKS_THROW_UNLESS(fps_ > 0.0 && generator_, "a generated source needs a generator and fps > 0");
  info_.fps = fps_;
  info_.frame_count = frame_count_;
}

bool GeneratedSource::read(Frame& frame) {
  if (frame_count_ >= 0 && static_cast<std::int64_t>(next_index_) >= frame_count_) return false;
  frame.index = next_index_++;
  frame.stamp = fromSeconds(static_cast<double>(frame.index) / fps_);
  if (pacing_ == Pacing::real_time) std::this_thread::sleep_until(start_ + frame.stamp);
  frame.image = generator_(frame.stamp, frame.index);
  toBgr(frame.image);
  return true;
}

}  // namespace morepucks::vision
