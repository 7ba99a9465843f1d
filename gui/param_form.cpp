// SPDX-License-Identifier: GPL-3.0-or-later
#include "param_form.hpp"

#include <QLineEdit>
#include <QVBoxLayout>
#include <sstream>

#include "morepucks/model/error.hpp"

namespace morepucks::gui {

ParamForm::ParamForm(QWidget* parent) : QWidget(parent) {
  auto* outer = new QVBoxLayout(this);
  outer->setContentsMargins(0, 0, 0, 0);
  layout_ = new QFormLayout;
  outer->addLayout(layout_);
  error_label_ = new QLabel;
  error_label_->setStyleSheet("color: #b00020");
  error_label_->setWordWrap(true);
  outer->addWidget(error_label_);
}

void ParamForm::setController(const control::ControllerInfo& info, const control::ParamSet* values) {
  while (layout_->rowCount() > 0) {
    layout_->removeRow(0);
  }
  fields_.clear();
  info_ = info;
  for (const auto& spec : info.params) {
    auto* edit = new QLineEdit;
    const control::ParamValue value =
        values != nullptr && values->values().count(spec.name) ? values->values().at(spec.name) : spec.default_value;
    std::string text = control::formatValue(value);
    if (spec.type == control::ParamType::text && text.size() >= 2) {
      text = text.substr(1, text.size() - 2);
    }
    edit->setText(QString::fromStdString(text));
    edit->setToolTip(QString::fromStdString(spec.doc + (spec.unit.empty() ? "" : " [" + spec.unit + "]")));
    connect(edit, &QLineEdit::textChanged, this, [this]() { revalidate(); });
    const QString label = QString::fromStdString(spec.name + (spec.unit.empty() ? "" : " (" + spec.unit + ")"));
    layout_->addRow(label, edit);
    fields_[spec.name] = edit;
  }
  revalidate();
}

bool ParamForm::setFieldText(const std::string& name, const QString& text) {
  auto it = fields_.find(name);
  if (it == fields_.end()) {
    return false;
  }
  it->second->setText(text);
  return true;
}

std::optional<control::ParamSet> ParamForm::values() const {
  std::map<std::string, control::ParamValue> given;
  for (const auto& spec : info_.params) {
    const std::string text = fields_.at(spec.name)->text().trimmed().toStdString();
    bool ok = true;
    switch (spec.type) {
      case control::ParamType::real: {
        double v = QString::fromStdString(text).toDouble(&ok);
        given[spec.name] = v;
        break;
      }
      case control::ParamType::integer: {
        const qlonglong v = QString::fromStdString(text).toLongLong(&ok);
        given[spec.name] = static_cast<std::int64_t>(v);
        break;
      }
      case control::ParamType::boolean:
        ok = text == "true" || text == "false";
        given[spec.name] = text == "true";
        break;
      case control::ParamType::text: given[spec.name] = text; break;
      case control::ParamType::real_list: {
        std::vector<double> list;
        std::string inner = text;
        if (!inner.empty() && inner.front() == '[') inner.erase(0, 1);
        if (!inner.empty() && inner.back() == ']') inner.pop_back();
        std::stringstream ss(inner);
        std::string item;
        while (ok && std::getline(ss, item, ',')) {
          if (QString::fromStdString(item).trimmed().isEmpty()) continue;
          list.push_back(QString::fromStdString(item).trimmed().toDouble(&ok));
        }
        given[spec.name] = list;
        break;
      }
    }
    if (!ok) {
      const_cast<ParamForm*>(this)->error_ =
          QString::fromStdString(spec.name + ": \"" + text + "\" is not a valid " + control::toString(spec.type));
      return std::nullopt;
    }
  }
  try {
    auto set = control::ParamSet::resolve(info_.params, given, info_.name);
    const_cast<ParamForm*>(this)->error_.clear();
    return set;
  } catch (const ParameterError& e) {
    const_cast<ParamForm*>(this)->error_ = QString::fromStdString(e.what());
    return std::nullopt;
  }
}

void ParamForm::revalidate() {
  const bool valid = values().has_value();
  error_label_->setText(error_);
  for (const auto& [name, edit] : fields_) {
    edit->setStyleSheet("");
  }
  if (!valid) {
    for (const auto& [name, edit] : fields_) {
      if (error_.contains(QString::fromStdString("\"" + name + "\"")) ||
          error_.startsWith(QString::fromStdString(name + ":"))) {
        edit->setStyleSheet("background: #fde7e9");
      }
    }
  }
  emit validityChanged(valid);
}

}  // namespace morepucks::gui
