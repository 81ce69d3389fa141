// The procedures shipped in procedures/ (MSPIPE_PROCEDURES), loaded for tests.
#pragma once

#include <memory>
#include <string>
#include <utility>

#include "procedure.hpp"

namespace mspipe::tasks::testing {

/// The shipped procedure `file`; null when it does not load.
inline std::shared_ptr<const Procedure> load_shipped_procedure(const std::string& file) {
  Diagnostics d;
  auto p = load_procedure(std::string(MSPIPE_PROCEDURES) + "/" + file, d);
  if (!p) return nullptr;
  return std::make_shared<const Procedure>(std::move(*p));
}

}  // namespace mspipe::tasks::testing
