#include "mspipe/io/text_lines.hpp"

#include <fstream>

#include "mspipe/error.hpp"

namespace mspipe {

void for_each_data_line(const std::filesystem::path& file,
                        const std::function<void(const std::string& text, int number)>& on_line) {
  std::ifstream in(file);
  if (!in) throw DataError(file.string(), "cannot open");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    const auto begin = line.find_first_not_of(" \t\r");
    if (begin == std::string::npos || line[begin] == '#') continue;
    const auto end = line.find_last_not_of(" \t\r");
    on_line(line.substr(begin, end - begin + 1), number);
  }
}

}  // namespace mspipe
