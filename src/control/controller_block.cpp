// SPDX-License-Identifier: GPL-3.0-or-later
#include "morepucks/control/controller_block.hpp"

#include <fmt/format.h>

#include "morepucks/control/registry.hpp"

namespace morepucks::control {

ControllerBlock readControllerBlock(const JsonNode& node) {
  node.expectObject({"name", "params"});
  const auto& registry = ControllerRegistry::instance();
  const JsonNode name = node.at("name");
  const ControllerInfo* info = registry.find(name.asString());
  if (info == nullptr) {
    name.fail(fmt::format("the name of a registered controller ({})", fmt::join(registry.names(), ", ")));
  }
  ControllerBlock block{info->name, {}, node, node.find("params")};
  block.params = block.params_node ? ParamSet::fromJson(info->params, *block.params_node, info->name)
                                   : ParamSet::resolve(info->params, {}, info->name);
  return block;
}

void checkControllerBlock(const ControllerBlock& block, const ResetContext& context) {
  try {
    ControllerRegistry::instance().check(block.name, block.params, context);
  } catch (const ParameterError& e) {
    (block.params_node ? *block.params_node : block.where).failWith(e.what());
  }
}

}  // namespace morepucks::control
