// SPDX-License-Identifier: GPL-3.0-or-later
// Names of the event kinds (the `kind` column of events.csv).
#include "morepucks/model/event.hpp"

namespace morepucks {

namespace {

struct KindName {
  EventKind kind;
  const char* name;
};

#define MOREPUCKS_EVENT_KIND_NAME(name) {EventKind::name, #name},
constexpr KindName kKindNames[] = {MOREPUCKS_EVENT_KINDS(MOREPUCKS_EVENT_KIND_NAME)};
#undef MOREPUCKS_EVENT_KIND_NAME

}  // namespace

const char* toString(EventKind kind) {
  for (const auto& k : kKindNames) {
    if (k.kind == kind) {
      return k.name;
    }
  }
  return "?";
}

std::optional<EventKind> eventKindNamed(std::string_view name) {
  for (const auto& k : kKindNames) {
    if (name == k.name) {
      return k.kind;
    }
  }
  return std::nullopt;
}

}  // namespace morepucks
