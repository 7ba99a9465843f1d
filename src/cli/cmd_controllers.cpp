// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli controllers [--json] [--plugins PATH]... [--check PLUGIN]: every registered control
// function with its parameters and source; --check runs the conformance suite on a plugin's.
#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/control/conformance.hpp"
#include "morepucks/control/plugin.hpp"
#include "morepucks/control/plugin_loader.hpp"
#include "morepucks/control/registry.hpp"
#include "morepucks/model/error.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace morepucks::cli {

namespace {

std::string rangeText(const control::ParamSpec& s) {
  using control::ParamType;
  if (s.type == ParamType::boolean) {
    return "";
  }
  if (s.type == ParamType::text) {
    return s.choices.empty() ? "" : fmt::format("one of {}", fmt::join(s.choices, "|"));
  }
  const auto bound = [](double v) {
    return std::isfinite(v) ? fmt::format("{}", v) : std::string(v < 0 ? "-inf" : "inf");
  };
  return fmt::format("[{}, {}]", bound(s.min), bound(s.max));
}

nlohmann::json toJson(const control::ControllerInfo& info, const std::string& source) {
  nlohmann::json c;
  c["name"] = info.name;
  c["family"] = info.family;
  c["summary"] = info.summary;
  c["scope"] = info.scope == control::ViewScope::whole_group ? "whole_group" : "neighbourhood";
  c["output"] = control::toString(info.output);
  c["reads_proximity"] = info.reads_proximity;
  c["params"] = nlohmann::json::array();
  for (const auto& p : info.params) {
    c["params"].push_back(control::toJson(p));
  }
  c["source"] = source;
  c["abi_version"] = MOREPUCKS_CONTROLLER_ABI_VERSION;  // a plugin of another version is refused
  return c;
}

void printText(const control::ControllerInfo& info, const std::string& source) {
  fmt::print("{}  [{}; output: {}{}{}{}]\n  {}\n", info.name, info.family, control::toString(info.output),
             info.scope == control::ViewScope::whole_group ? "; sees the whole group" : "",
             info.reads_proximity ? "; reads the IR sensors" : "",
             source == control::kBuiltInSource ? std::string() : "; from " + source, info.summary);
  for (const auto& p : info.params) {
    fmt::print("    {:<16} {:<9} default {:<10} {:<16} {:<8} {}\n", p.name, control::toString(p.type),
               control::formatValue(p.default_value), rangeText(p), p.unit, p.doc);
  }
  fmt::print("\n");
}

/// Loads `plugin` and runs the conformance suite on each of its controllers; 0 when all conform.
int checkPlugin(const std::string& plugin) {
  const auto loaded = control::loadPlugin(plugin);
  const auto& registry = control::ControllerRegistry::instance();
  int failed = 0;
  for (const auto& name : loaded.controllers) {
    const auto problems = control::checkConformance(name, registry);
    fmt::print("{}: {}\n", name, problems.empty() ? "conforms" : fmt::format("{} problem(s)", problems.size()));
    for (const auto& p : problems) {
      fmt::print("  {}\n", p);
    }
    failed += problems.empty() ? 0 : 1;
  }
  if (failed > 0) {
    throw Error(fmt::format("{} of the {} controller(s) of {} fail the conformance suite", failed,
                            loaded.controllers.size(), loaded.file));
  }
  return 0;
}

}  // namespace

void addControllersCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand("controllers", "List the registered control functions and their parameters");
  auto json = std::make_shared<bool>(false);
  auto check = std::make_shared<std::string>();
  sub->add_flag("--json", *json, "Machine-readable output");
  sub->add_option("--check", *check, "Run the conformance suite on each controller of this plugin file");
  auto loadPlugins = addPluginsOption(*sub);
  commands.push_back({sub, [json, check, loadPlugins]() {
                        loadPlugins();
                        if (!check->empty()) {
                          return checkPlugin(*check);
                        }
                        const auto& registry = control::ControllerRegistry::instance();
                        nlohmann::json out = nlohmann::json::array();
                        for (const auto& info : registry.all()) {
                          const std::string source = registry.source(info.name);
                          if (*json) {
                            out.push_back(toJson(info, source));
                          } else {
                            printText(info, source);
                          }
                        }
                        if (*json) {
                          fmt::print("{}\n", out.dump(2));
                        }
                        return 0;
                      }});
}

}  // namespace morepucks::cli
