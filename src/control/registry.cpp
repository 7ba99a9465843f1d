// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/control/registry.hpp"

#include <fmt/format.h>

#include "morepucks/model/error.hpp"

namespace morepucks::control {

const char* toString(CommandKind kind) {
  switch (kind) {
    case CommandKind::velocity: return "velocity";
    case CommandKind::acceleration: return "acceleration";
    case CommandKind::unicycle: return "unicycle";
    case CommandKind::wheel_speeds: return "wheel_speeds";
    case CommandKind::force: return "force";
  }
  return "?";
}

void ControllerRegistry::check(const std::string& name, const ParamSet& params, const ResetContext& context) const {
  create(name, params)->reset(context);
}

ControllerRegistry& ControllerRegistry::instance() {
  static ControllerRegistry registry;
  return registry;
}

void ControllerRegistry::add(ControllerInfo info, ControllerFactory factory) {
  if (info.name.empty()) {
    throw InvalidArgument("controller registered with an empty name");
  }
  std::lock_guard<std::mutex> lock(mutex_);
  if (entries_.count(info.name) != 0) {
    throw InvalidArgument(fmt::format("controller \"{}\" registered twice", info.name));
  }
  // Check the declared defaults once, here, so a broken declaration fails at start-up.
  (void)ParamSet::resolve(info.params, {}, info.name);
  const std::string name = info.name;
  entries_.emplace(name, Entry{std::move(info), std::move(factory)});
}

const ControllerInfo* ControllerRegistry::find(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto it = entries_.find(name);
  return it == entries_.end() ? nullptr : &it->second.info;
}

std::vector<std::string> ControllerRegistry::names() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<std::string> out;
  for (const auto& [name, e] : entries_) {
    out.push_back(name);
  }
  return out;
}

std::vector<ControllerInfo> ControllerRegistry::all() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<ControllerInfo> out;
  for (const auto& [name, e] : entries_) {
    out.push_back(e.info);
  }
  return out;
}

const ControllerRegistry::Entry& ControllerRegistry::entry(const std::string& name) const {
  const auto it = entries_.find(name);
  if (it == entries_.end()) {
    std::vector<std::string> known;
    for (const auto& [n, e] : entries_) {
      known.push_back(n);
    }
    throw Error(fmt::format("unknown controller \"{}\" (registered: {})", name, fmt::join(known, ", ")));
  }
  return it->second;
}

ParamSet ControllerRegistry::resolve(const std::string& name, const std::map<std::string, ParamValue>& given) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return ParamSet::resolve(entry(name).info.params, given, name);
}

std::unique_ptr<ControlFunction> ControllerRegistry::create(const std::string& name, const ParamSet& params) const {
  ControllerFactory factory;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    factory = entry(name).factory;
  }
  return factory(params);
}

}  // namespace morepucks::control
