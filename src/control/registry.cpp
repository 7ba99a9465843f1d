// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/control/registry.hpp"

#include <set>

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

void ControllerRegistry::add(ControllerInfo info, ControllerFactory factory, const std::string& source) {
  std::vector<std::pair<ControllerInfo, ControllerFactory>> one;
  one.emplace_back(std::move(info), std::move(factory));
  addAll(std::move(one), source);
}

// NOLINTNEXTLINE(performance-unnecessary-value-param): the controller ABI's signature (plugins call it)
void ControllerRegistry::addAll(std::vector<std::pair<ControllerInfo, ControllerFactory>> controllers,
                                const std::string& source) {
  std::lock_guard<std::mutex> lock(mutex_);
  std::set<std::string> adding;
  for (const auto& [info, factory] : controllers) {
    if (info.name.empty()) {
      throw InvalidArgument("controller registered with an empty name");
    }
    if (const auto it = entries_.find(info.name); it != entries_.end()) {
      throw InvalidArgument(
          fmt::format("controller \"{}\" registered twice (already registered by {})", info.name, it->second.source));
    }
    if (!adding.insert(info.name).second) {
      throw InvalidArgument(fmt::format("controller \"{}\" registered twice by {}", info.name, source));
    }
    // Check the declared defaults once, here, so a broken declaration fails at start-up.
    (void)ParamSet::resolve(info.params, {}, info.name);
  }
  for (auto& [info, factory] : controllers) {
    const std::string name = info.name;
    entries_.emplace(name, Entry{std::move(info), std::move(factory), source});
  }
}

std::string ControllerRegistry::source(const std::string& name) const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entry(name).source;
}

bool ControllerRegistry::hasSource(const std::string& source) const {
  std::lock_guard<std::mutex> lock(mutex_);
  for (const auto& [name, e] : entries_) {
    if (e.source == source) {
      return true;
    }
  }
  return false;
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
