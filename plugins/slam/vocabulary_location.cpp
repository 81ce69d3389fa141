#include "vocabulary_location.hpp"

#include <string>
#include <vector>

#include <boost/dll/runtime_symbol_info.hpp>

#include "mspipe/error.hpp"

namespace mspipe::slam {

namespace fs = std::filesystem;

fs::path builtin_vocabulary() {
  std::vector<fs::path> tried;
  try {
    const fs::path here = fs::path(boost::dll::this_line_location().string()).parent_path();
    tried.push_back((here / MSPIPE_SLAM_DATA_FROM_PLUGIN / MSPIPE_SLAM_VOCABULARY_NAME).lexically_normal());
  } catch (const std::exception&) {
  }
  tried.emplace_back(MSPIPE_SLAM_SOURCE_VOCABULARY);
  for (const fs::path& p : tried)
    if (fs::is_regular_file(p)) return p;
  std::string list;
  for (const fs::path& p : tried) list += (list.empty() ? "" : ", ") + p.string();
  throw ConfigError("the built-in SLAM vocabulary is missing (looked in " + list +
                    "): set 'vocabulary' to a .msvoc file");
}

}  // namespace mspipe::slam
