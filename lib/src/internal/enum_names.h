// The FromString half of an enum's names. Each enum spells its names once, in the switch of its
// XToString; XFromString searches that function's results, so the two cannot disagree.
#pragma once

#include <initializer_list>
#include <string_view>

#include "convexstitch/core/status.h"

namespace convexstitch::internal {

// Sets *value to the enumerator of `values` whose name is `name`; false (and *value unchanged)
// if there is none. `values` lists every enumerator.
template <typename Enum>
bool EnumFromName(std::string_view name,
                  std::initializer_list<Enum> values,
                  std::string_view (*to_string)(Enum),
                  Enum* value) {
  CONVEXSTITCH_CHECK(value != nullptr, "the output enum must not be null");
  for (const Enum candidate : values) {
    if (name == to_string(candidate)) {
      *value = candidate;
      return true;
    }
  }
  return false;
}

}  // namespace convexstitch::internal
