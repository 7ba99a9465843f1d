// SPDX-License-Identifier: GPL-3.0-or-later
// morepucks-cli controllers [--json]: every registered control function with its parameters.
#include <cmath>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "morepucks/control/registry.hpp"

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

}  // namespace

void addControllersCommand(CLI::App& app, CommandList& commands) {
  auto* sub = app.add_subcommand("controllers", "List the registered control functions and their parameters");
  auto json = std::make_shared<bool>(false);
  sub->add_flag("--json", *json, "Machine-readable output");
  commands.push_back(
      {sub, [json]() {
         const auto all = control::ControllerRegistry::instance().all();
         if (*json) {
           nlohmann::json out = nlohmann::json::array();
           for (const auto& info : all) {
             nlohmann::json c;
             c["name"] = info.name;
             c["family"] = info.family;
             c["summary"] = info.summary;
             c["scope"] = info.scope == control::ViewScope::whole_group ? "whole_group" : "neighbourhood";
             c["output"] = control::toString(info.output);
             c["params"] = nlohmann::json::array();
             for (const auto& p : info.params) {
               c["params"].push_back(control::toJson(p));
             }
             out.push_back(c);
           }
           fmt::print("{}\n", out.dump(2));
           return 0;
         }
         for (const auto& info : all) {
           fmt::print("{}  [{}; output: {}{}]\n  {}\n", info.name, info.family, control::toString(info.output),
                      info.scope == control::ViewScope::whole_group ? "; sees the whole group" : "", info.summary);
           for (const auto& p : info.params) {
             fmt::print("    {:<16} {:<9} default {:<10} {:<16} {:<8} {}\n", p.name, control::toString(p.type),
                        control::formatValue(p.default_value), rangeText(p), p.unit, p.doc);
           }
           fmt::print("\n");
         }
         return 0;
       }});
}

}  // namespace morepucks::cli
