// SPDX-License-Identifier: GPL-3.0-or-later
// The camera settings dialog: device, format, exposure, gain and white balance, and what the source reports.
#pragma once

#include <QCheckBox>
#include <QComboBox>
#include <QDialog>
#include <QDoubleSpinBox>
#include <QGroupBox>
#include <QLabel>
#include <QLineEdit>
#include <QSpinBox>
#include <optional>

#include "morepucks/vision/frame_source.hpp"

namespace morepucks::gui {

/// Camera settings: device, resolution, frame rate and pixel format (before Start), exposure,
/// gain and white balance (also while running, applied between two frames), next to what the
/// camera reports it uses. For the simulated arena or a video, it shows what the source delivers.
class CameraDialog : public QDialog {
  Q_OBJECT

 public:
  enum class Mode {
    before_start,    ///< every setting can change; applied when the experiment starts
    running_camera,  ///< only exposure / gain / white balance; applied now
    not_a_camera     ///< nothing to set: the simulated arena or a video file
  };
  CameraDialog(const vision::CameraSettings& settings, Mode mode, QWidget* parent = nullptr);
  /// What the source reports (after start); refreshed by the owner after an apply.
  void showReport(const std::optional<vision::CameraReport>& report);
  vision::CameraSettings settings() const;
  QString reportText() const { return report_->text(); }

 signals:
  /// "Apply" pressed: the owner applies (now or at Start) and calls showReport.
  void applyRequested(vision::CameraSettings settings);

 private:
  QGroupBox* buildFormat(const vision::CameraSettings& settings);
  QGroupBox* buildImage(const vision::CameraSettings& settings);

  QLineEdit* device_;
  QSpinBox* width_;
  QSpinBox* height_;
  QDoubleSpinBox* fps_;
  QComboBox* fourcc_;
  QComboBox* auto_exposure_;
  QCheckBox* set_exposure_;
  QDoubleSpinBox* exposure_;
  QCheckBox* set_gain_;
  QDoubleSpinBox* gain_;
  QComboBox* auto_wb_;
  QCheckBox* set_wb_;
  QSpinBox* wb_k_;
  QLabel* report_;
};

}  // namespace morepucks::gui
