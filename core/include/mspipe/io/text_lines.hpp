// Line-oriented data files (TUM lists and trajectories, EuRoC CSVs): every
// reader skips blank lines and '#' comments and reports problems by line.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "mspipe/export.hpp"

namespace mspipe {

/// `text` without the spaces, tabs, '\r' and '\n' at its two ends.
MSPIPE_API std::string trimmed(const std::string& text);

/// Calls `on_line(text, number)` for each line of `file` that is not blank and
/// does not start with '#' (after leading white space, which is removed, as is
/// trailing white space and '\r'); `number` is 1-based. Throws DataError when
/// the file cannot be opened; `on_line` throws DataError(file, number, ...) for
/// a malformed line.
MSPIPE_API void for_each_data_line(const std::filesystem::path& file,
                                   const std::function<void(const std::string& text, int number)>& on_line);

}  // namespace mspipe
