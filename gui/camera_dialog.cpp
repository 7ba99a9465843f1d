// SPDX-License-Identifier: GPL-3.0-or-later
// CameraDialog: its two groups of settings, the report of the source, and the settings it returns.
#include "camera_dialog.hpp"

#include <QDialogButtonBox>
#include <QFormLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QPushButton>
#include <QVBoxLayout>

namespace morepucks::gui {
namespace {

// "leave as it is" / on / off for an optional switch.
QComboBox* triState(const std::optional<bool>& value) {
  auto* box = new QComboBox;
  box->addItems({"leave as the camera has it", "on", "off"});
  box->setCurrentIndex(!value ? 0 : (*value ? 1 : 2));
  return box;
}

std::optional<bool> triStateValue(const QComboBox* box) {
  if (box->currentIndex() == 0) return std::nullopt;
  return box->currentIndex() == 1;
}

QString reported(double v, int decimals = 1) {
  return v < 0 ? QString("n/a") : QString::number(v, 'f', decimals);
}

}  // namespace

CameraDialog::CameraDialog(const vision::CameraSettings& s, Mode mode, QWidget* parent) : QDialog(parent) {
  setWindowTitle("Camera settings");
  auto* layout = new QVBoxLayout(this);
  QGroupBox* format = buildFormat(s);
  layout->addWidget(format);
  QGroupBox* image = buildImage(s);
  layout->addWidget(image);

  report_ = new QLabel(mode == Mode::before_start ? "not started: the camera reports its settings once the "
                                                    "experiment starts"
                                                  : "-");
  report_->setWordWrap(true);
  report_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  auto* rg = new QGroupBox("What the source reports");
  auto* rl = new QVBoxLayout(rg);
  rl->addWidget(report_);
  layout->addWidget(rg);

  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Close);
  auto* apply =
      buttons->addButton(mode == Mode::running_camera ? "Apply now" : "Apply at Start", QDialogButtonBox::ApplyRole);
  apply->setObjectName("camera-apply");
  connect(apply, &QPushButton::clicked, this, [this]() { emit applyRequested(settings()); });
  connect(buttons, &QDialogButtonBox::rejected, this, &QDialog::reject);
  layout->addWidget(buttons);

  format->setEnabled(mode == Mode::before_start);
  image->setEnabled(mode != Mode::not_a_camera);
  apply->setEnabled(mode != Mode::not_a_camera);
}

QGroupBox* CameraDialog::buildFormat(const vision::CameraSettings& s) {
  auto* format = new QGroupBox("Device and format (before Start)");
  auto* fl = new QFormLayout(format);
  device_ = new QLineEdit(QString::fromStdString(s.device));
  device_->setToolTip("V4L2 device index (0) or path (/dev/video2)");
  width_ = new QSpinBox;
  width_->setRange(16, 8192);
  width_->setValue(s.width_px);
  height_ = new QSpinBox;
  height_->setRange(16, 8192);
  height_->setValue(s.height_px);
  fps_ = new QDoubleSpinBox;
  fps_->setRange(1, 1000);
  fps_->setValue(s.fps);
  fourcc_ = new QComboBox;
  fourcc_->setEditable(true);
  fourcc_->addItems({"MJPG", "YUYV", ""});
  fourcc_->setCurrentText(QString::fromStdString(s.fourcc));
  fl->addRow("Device", device_);
  auto* res = new QHBoxLayout;
  res->addWidget(width_);
  res->addWidget(new QLabel("×"));
  res->addWidget(height_);
  res->addWidget(new QLabel("px"));
  fl->addRow("Resolution", res);
  fl->addRow("Frame rate (fps)", fps_);
  fl->addRow("Pixel format", fourcc_);
  return format;
}

QGroupBox* CameraDialog::buildImage(const vision::CameraSettings& s) {
  auto* image = new QGroupBox("Exposure and colour (also while running)");
  auto* il = new QFormLayout(image);
  auto_exposure_ = triState(s.auto_exposure);
  set_exposure_ = new QCheckBox("set");
  set_exposure_->setChecked(s.exposure.has_value());
  exposure_ = new QDoubleSpinBox;
  exposure_->setRange(-10000, 100000);
  exposure_->setValue(s.exposure.value_or(100));
  set_gain_ = new QCheckBox("set");
  set_gain_->setChecked(s.gain.has_value());
  gain_ = new QDoubleSpinBox;
  gain_->setRange(0, 10000);
  gain_->setValue(s.gain.value_or(0));
  auto_wb_ = triState(s.auto_white_balance);
  auto_wb_->setToolTip("keep it off: auto white balance changes the marker colours, which are the robots' identities");
  set_wb_ = new QCheckBox("set");
  set_wb_->setChecked(s.white_balance_k.has_value());
  wb_k_ = new QSpinBox;
  wb_k_->setRange(1000, 20000);
  wb_k_->setSingleStep(100);
  wb_k_->setValue(static_cast<int>(s.white_balance_k.value_or(4600)));
  il->addRow("Auto exposure", auto_exposure_);
  auto* e = new QHBoxLayout;
  e->addWidget(set_exposure_);
  e->addWidget(exposure_);
  il->addRow("Exposure (driver units)", e);
  auto* g = new QHBoxLayout;
  g->addWidget(set_gain_);
  g->addWidget(gain_);
  il->addRow("Gain", g);
  il->addRow("Auto white balance", auto_wb_);
  auto* w = new QHBoxLayout;
  w->addWidget(set_wb_);
  w->addWidget(wb_k_);
  il->addRow("White balance (K)", w);
  return image;
}

vision::CameraSettings CameraDialog::settings() const {
  vision::CameraSettings s;
  s.device = device_->text().trimmed().toStdString();
  s.width_px = width_->value();
  s.height_px = height_->value();
  s.fps = fps_->value();
  s.fourcc = fourcc_->currentText().trimmed().toStdString();
  s.auto_exposure = triStateValue(auto_exposure_);
  if (set_exposure_->isChecked()) s.exposure = exposure_->value();
  if (set_gain_->isChecked()) s.gain = gain_->value();
  s.auto_white_balance = triStateValue(auto_wb_);
  if (set_wb_->isChecked()) s.white_balance_k = wb_k_->value();
  return s;
}

void CameraDialog::showReport(const std::optional<vision::CameraReport>& r) {
  if (!r) {
    return;
  }
  QString text = QString(
                     "%1: %2 × %3 px at %4 fps; auto exposure %5, exposure %6, gain %7, auto white balance %8, "
                     "white balance %9 K")
                     .arg(QString::fromStdString(r->backend))
                     .arg(r->width_px)
                     .arg(r->height_px)
                     .arg(reported(r->fps))
                     .arg(reported(r->auto_exposure, 0))
                     .arg(reported(r->exposure))
                     .arg(reported(r->gain))
                     .arg(reported(r->auto_white_balance, 0))
                     .arg(reported(r->white_balance_k, 0));
  for (const auto& w : r->warnings) {
    text += "\n⚠ " + QString::fromStdString(w);
  }
  report_->setText(text);
}

}  // namespace morepucks::gui
