// Looking a name up in a registry (filters/filter.h's kernelInfos(),
// models/model.h's modelInfos(), ...): one rule for every "unknown ...
// (expected a, b or c)" message.
#pragma once

#include <fmt/format.h>

#include <string_view>

#include "volsample/core/error.h"
#include "volsample/core/strings.h"

namespace vs {

/// The entry of `infos` whose `name` is `name`; throws vs::Error
/// "unknown WHAT 'NAME' (expected a, b or c)" listing the registry's names.
template <class Infos>
const auto& findByName(const Infos& infos, std::string_view name, std::string_view what) {
  for (const auto& info : infos)
    if (info.name == name) return info;
  throw Error(fmt::format("unknown {} '{}' (expected {})", what, name, joinOr(namesOf(infos))));
}

}  // namespace vs
